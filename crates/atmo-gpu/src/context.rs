//! The GPU device: one adapter and queue, chosen on the Vulkan backend by default.

/// Why no GPU could be used.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter on the requested backends.
    #[error(
        "no GPU adapter found on {backends} (install a Vulkan driver: your GPU vendor's, or Mesa's software \
         driver with `sudo apt-get install mesa-vulkan-drivers libvulkan1`; ATMO_WGPU_BACKEND=vulkan|metal|dx12|gl \
         picks another backend)"
    )]
    NoAdapter {
        /// The backends that were searched.
        backends: String,
    },
    /// The adapter refused the device (missing features or limits).
    #[error("the GPU adapter {adapter} refused a device: {reason}")]
    Device {
        /// The adapter's name.
        adapter: String,
        /// wgpu's reason.
        reason: String,
    },
    /// A shader or pipeline failed validation (a bug in atmo's WGSL).
    #[error("GPU validation error: {0}")]
    Validation(String),
    /// Settings that cannot work together.
    #[error("invalid GPU settings: {0}")]
    Settings(String),
    /// Reading results back failed.
    #[error("GPU read-back failed: {0}")]
    Readback(String),
}

/// A device and its queue, with what the adapter is.
#[derive(Debug)]
pub struct GpuContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter's name, driver and backend.
    pub adapter_info: wgpu::AdapterInfo,
    /// Whether the precompute reads its f32 tables through the hardware's bilinear filter
    /// (`shaders/filtered_transmittance.wgsl`, `shaders/filtered_scattering.wgsl`) instead of
    /// four `textureLoad` taps and the arithmetic of the CPU twin. Default: where the adapter
    /// has `FLOAT32_FILTERABLE`. On lavapipe, which filters in f32, the values are the same
    /// within 1.3e-6 relative, the single-scattering pass takes 0.64..0.76x the time and the
    /// multiple scattering 0.52..0.60x; an adapter with 8-bit filter weights is off by at
    /// most 1/512 of the difference between neighbouring texels. Set it to `false` for reads
    /// exact on any adapter. A fog's tables, read in their logarithm, are loaded either way.
    pub filtered_precompute_reads: bool,
    /// The query set of [`GpuContext::start_gpu_timing`] (`None` without timestamp queries).
    timestamps: Option<PassTimestamps>,
    /// Bilinear, clamped to the edge: the filtered precompute reads' sampler.
    linear_sampler: wgpu::Sampler,
}

/// Timestamp queries written around the passes of one timing scope
/// ([`GpuContext::start_gpu_timing`] .. [`GpuContext::gpu_seconds`]).
#[derive(Debug)]
struct PassTimestamps {
    query_set: wgpu::QuerySet,
    /// `QUERY_RESOLVE | COPY_SRC`, 8 bytes a query.
    resolve: wgpu::Buffer,
    scope: std::sync::Mutex<TimingScope>,
}

/// The state of the timing scope.
#[derive(Debug, Default)]
struct TimingScope {
    /// Whether a scope is open: passes outside one are not timed.
    open: bool,
    /// Queries claimed in the scope, 2 a pass (its beginning and end).
    used: u32,
    /// Whether a pass went untimed (the query set full, or a compute pass on a CPU adapter):
    /// the scope's time is then unknown.
    incomplete: bool,
}

/// Queries in the set: 2 a pass, enough for the largest timed step (one pass each so far).
const TIMESTAMP_QUERIES: u32 = 256;

/// The backends to search: `ATMO_WGPU_BACKEND` when set, else Vulkan, Metal and DX12
/// (not GL: Mesa's GL path writes only the first slice of 3D storage textures).
pub fn backends_from_env() -> wgpu::Backends {
    match std::env::var("ATMO_WGPU_BACKEND").ok().as_deref().map(str::to_ascii_lowercase).as_deref() {
        Some("vulkan") => wgpu::Backends::VULKAN,
        Some("metal") => wgpu::Backends::METAL,
        Some("dx12") => wgpu::Backends::DX12,
        Some("gl") => wgpu::Backends::GL,
        _ => wgpu::Backends::VULKAN | wgpu::Backends::METAL | wgpu::Backends::DX12,
    }
}

impl GpuContext {
    /// A headless device on [`backends_from_env`], with `FLOAT32_FILTERABLE` and timestamp
    /// queries when the adapter has them.
    pub fn new() -> Result<Self, GpuError> {
        Self::with_backends(backends_from_env())
    }

    /// A headless device on the given backends.
    pub fn with_backends(backends: wgpu::Backends) -> Result<Self, GpuError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends;
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .map_err(|_| GpuError::NoAdapter { backends: format!("{backends:?}") })?;
        let adapter_info = adapter.get_info();
        let wanted = wgpu::Features::FLOAT32_FILTERABLE | wgpu::Features::TIMESTAMP_QUERY;
        let features = adapter.features() & wanted;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("atmo"),
            required_features: features,
            required_limits: wgpu::Limits::default().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| GpuError::Device { adapter: adapter_info.name.clone(), reason: e.to_string() })?;
        let has_timestamps = features.contains(wgpu::Features::TIMESTAMP_QUERY);
        let timestamps = has_timestamps.then(|| PassTimestamps {
            query_set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("atmo pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: TIMESTAMP_QUERIES,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("atmo pass timestamps"),
                size: TIMESTAMP_QUERIES as u64 * 8,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            scope: Default::default(),
        });
        let linear_sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("atmo precompute reads"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            ..Default::default()
        });
        let filtered_precompute_reads = features.contains(wgpu::Features::FLOAT32_FILTERABLE);
        Ok(GpuContext { device, queue, adapter_info, filtered_precompute_reads, timestamps, linear_sampler })
    }

    /// The sampler of the filtered precompute reads ([`GpuContext::filtered_precompute_reads`]):
    /// bilinear, clamped to the edge.
    pub fn linear_sampler(&self) -> &wgpu::Sampler {
        &self.linear_sampler
    }

    /// Opens a timing scope: the passes recorded until [`GpuContext::gpu_seconds`] through
    /// [`GpuContext::dispatch`], [`GpuContext::compute_timestamp_writes`] or
    /// [`GpuContext::render_timestamp_writes`] get timestamp queries. One scope at a time.
    pub fn start_gpu_timing(&self) {
        if let Some(t) = &self.timestamps {
            *t.scope.lock().unwrap_or_else(|e| e.into_inner()) = TimingScope { open: true, ..Default::default() };
        }
    }

    /// Claims the next pair of queries of the open scope: `(begin, end)` indices.
    fn claim_timestamp_pair(&self) -> Option<(&wgpu::QuerySet, u32)> {
        let t = self.timestamps.as_ref()?;
        let mut scope = t.scope.lock().unwrap_or_else(|e| e.into_inner());
        if !scope.open {
            return None;
        }
        if scope.used + 2 > TIMESTAMP_QUERIES {
            scope.incomplete = true;
            return None;
        }
        scope.used += 2;
        Some((&t.query_set, scope.used - 2))
    }

    /// The timestamp writes for a compute pass in the open scope (`None` outside one,
    /// without timestamp queries, or on a CPU adapter).
    ///
    /// Not on CPU adapters because Mesa's lavapipe (15.0.6 here) writes a compute pass's
    /// timestamps when it next flushes, not around the dispatch: measured, a single-scattering
    /// dispatch of 0.99 s between timestamps 3.6 us apart, both written after it ran. Its
    /// render-pass timestamps are right (a 1280 x 720 sky frame: 0.250 s between them,
    /// 0.251 s of wall clock), so those are kept.
    pub fn compute_timestamp_writes(&self) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        if !self.times_compute_passes() {
            if let Some(t) = &self.timestamps {
                let mut scope = t.scope.lock().unwrap_or_else(|e| e.into_inner());
                scope.incomplete |= scope.open;
            }
            return None;
        }
        self.claim_timestamp_pair().map(|(query_set, i)| wgpu::ComputePassTimestampWrites {
            query_set,
            beginning_of_pass_write_index: Some(i),
            end_of_pass_write_index: Some(i + 1),
        })
    }

    /// Whether the device has timestamp queries (per-pass GPU timings).
    pub fn has_timestamps(&self) -> bool {
        self.timestamps.is_some()
    }

    /// Whether compute passes get timestamp queries: the adapter has them and is not a CPU
    /// adapter ([`GpuContext::compute_timestamp_writes`]).
    pub fn times_compute_passes(&self) -> bool {
        self.has_timestamps() && self.adapter_info.device_type != wgpu::DeviceType::Cpu
    }

    /// The timestamp writes for a render pass in the open scope.
    pub fn render_timestamp_writes(&self) -> Option<wgpu::RenderPassTimestampWrites<'_>> {
        self.claim_timestamp_pair().map(|(query_set, i)| wgpu::RenderPassTimestampWrites {
            query_set,
            beginning_of_pass_write_index: Some(i),
            end_of_pass_write_index: Some(i + 1),
        })
    }

    /// Closes the scope and returns the GPU seconds its passes took, summed (each pass from
    /// its beginning to its end timestamp, times the queue's timestamp period). `None`
    /// without timestamp queries, when no pass was recorded, or when one went untimed (the
    /// query set full, or a compute pass on a CPU adapter). Waits for the GPU.
    pub fn gpu_seconds(&self) -> Result<Option<f64>, GpuError> {
        let Some(t) = &self.timestamps else { return Ok(None) };
        let scope = std::mem::take(&mut *t.scope.lock().unwrap_or_else(|e| e.into_inner()));
        if scope.used == 0 || scope.incomplete {
            return Ok(None);
        }
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        encoder.resolve_query_set(&t.query_set, 0..scope.used, &t.resolve, 0);
        self.queue.submit([encoder.finish()]);
        let bytes = self.read_buffer(&t.resolve)?;
        // Copied rather than cast: the read-back bytes need not be 8-aligned.
        let ticks: Vec<u64> = bytemuck::pod_collect_to_vec(&bytes[..scope.used as usize * 8]);
        let period_ns = self.queue.get_timestamp_period() as f64;
        let total: u64 = ticks.chunks_exact(2).map(|p| p[1].saturating_sub(p[0])).sum();
        Ok(Some(total as f64 * period_ns * 1e-9))
    }

    /// A compute pipeline from WGSL `source` with entry point `main` and a layout derived
    /// from the shader; the atmosphere uniform for binding 0 of group 0. A source holding
    /// `common.wgsl` gets its `REFINED_TABLE_AXES` override from the atmosphere
    /// ([`crate::uniforms::AtmosphereUniform::uses_refined_axes`]: Bruneton's axes compile
    /// the thin layer's paths out).
    pub fn compute_pipeline(
        &self,
        label: &str,
        source: String,
        atmosphere: &crate::uniforms::AtmosphereUniform,
    ) -> (wgpu::ComputePipeline, wgpu::Buffer) {
        let refined = [atmosphere.refined_axes_constant()];
        let holds_override = source.contains(&format!("override {}", crate::uniforms::REFINED_TABLE_AXES));
        let constants: &[(&str, f64)] = if holds_override { &refined } else { &[] };
        self.compute_pipeline_with_constants(label, source, atmosphere, constants)
    }

    /// [`GpuContext::compute_pipeline`] with values for the shader's `override` constants
    /// (which paths it compiles in: a software rasteriser runs both sides of a branch).
    pub fn compute_pipeline_with_constants(
        &self,
        label: &str,
        source: String,
        atmosphere: &crate::uniforms::AtmosphereUniform,
        constants: &[(&str, f64)],
    ) -> (wgpu::ComputePipeline, wgpu::Buffer) {
        use wgpu::util::DeviceExt;
        let module = self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        });
        let pipeline = self.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(label),
            layout: None,
            module: &module,
            entry_point: Some("main"),
            compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
            cache: None,
        });
        let uniform = self.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("atmosphere"),
            contents: bytemuck::bytes_of(atmosphere),
            usage: wgpu::BufferUsages::UNIFORM,
        });
        (pipeline, uniform)
    }

    /// Records one compute pass of `pipeline` with `bind_group` (group 0) over `workgroups`
    /// and submits it.
    pub fn dispatch(
        &self,
        label: &str,
        pipeline: &wgpu::ComputePipeline,
        bind_group: &wgpu::BindGroup,
        workgroups: [u32; 3],
    ) {
        self.dispatch_groups(label, pipeline, &[bind_group], workgroups);
    }

    /// [`GpuContext::dispatch`] with `bind_groups` as groups 0, 1, ...
    pub fn dispatch_groups(
        &self,
        label: &str,
        pipeline: &wgpu::ComputePipeline,
        bind_groups: &[&wgpu::BindGroup],
        workgroups: [u32; 3],
    ) {
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) });
        {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: self.compute_timestamp_writes(),
            });
            pass.set_pipeline(pipeline);
            for (k, group) in bind_groups.iter().enumerate() {
                pass.set_bind_group(k as u32, *group, &[]);
            }
            pass.dispatch_workgroups(workgroups[0], workgroups[1], workgroups[2]);
        }
        self.queue.submit([encoder.finish()]);
    }

    /// The context for a test: `None` (after saying why on stderr) when there is no GPU,
    /// except with `CI=true`, where a missing adapter is a failure and this panics.
    pub fn for_tests() -> Option<Self> {
        match Self::new() {
            Ok(ctx) => Some(ctx),
            Err(e) if std::env::var("CI").is_ok_and(|v| v == "true") => panic!("CI=true and no GPU: {e}"),
            Err(e) => {
                eprintln!("skipped, no GPU: {e}");
                None
            }
        }
    }

    /// Waits until the GPU has finished all submitted work.
    pub fn wait(&self) -> Result<(), GpuError> {
        self.device.poll(wgpu::PollType::wait_indefinitely()).map(|_| ()).map_err(|e| GpuError::Readback(e.to_string()))
    }

    /// Runs `f` and returns the first validation error it raised on the device.
    pub fn validated<T>(&self, f: impl FnOnce() -> T) -> Result<T, GpuError> {
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let value = f();
        match pollster::block_on(scope.pop()) {
            Some(e) => Err(GpuError::Validation(e.to_string())),
            None => Ok(value),
        }
    }

    /// Copies `buffer` (a `COPY_SRC` buffer) to the CPU.
    pub fn read_buffer(&self, buffer: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("atmo readback"),
            size: buffer.size(),
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, buffer.size());
        self.queue.submit([encoder.finish()]);
        self.map_and_read(&staging)
    }

    fn map_and_read(&self, staging: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
        let (tx, rx) = std::sync::mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, .., move |r| {
            let _ = tx.send(r);
        });
        self.wait()?;
        rx.recv().map_err(|e| GpuError::Readback(e.to_string()))?.map_err(|e| GpuError::Readback(e.to_string()))?;
        let bytes = staging.get_mapped_range(..).map_err(|e| GpuError::Readback(e.to_string()))?.to_vec();
        staging.unmap();
        Ok(bytes)
    }

    /// Copies a 2D or 3D texture of `bytes_per_texel` to the CPU, row-major, tightly packed.
    pub fn read_texture(&self, texture: &wgpu::Texture, bytes_per_texel: u32) -> Result<Vec<u8>, GpuError> {
        let size = texture.size();
        let row = size.width * bytes_per_texel;
        let padded = row.div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT) * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("atmo texture readback"),
            size: padded as u64 * size.height as u64 * size.depth_or_array_layers as u64,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: None });
        encoder.copy_texture_to_buffer(
            texture.as_image_copy(),
            wgpu::TexelCopyBufferInfo {
                buffer: &staging,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(padded),
                    rows_per_image: Some(size.height),
                },
            },
            size,
        );
        self.queue.submit([encoder.finish()]);
        let bytes = self.map_and_read(&staging)?;
        let mut out = Vec::with_capacity((row * size.height * size.depth_or_array_layers) as usize);
        for r in 0..(size.height * size.depth_or_array_layers) as usize {
            out.extend_from_slice(&bytes[r * padded as usize..r * padded as usize + row as usize]);
        }
        Ok(out)
    }
}
