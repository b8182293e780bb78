//! The atmosphere as the shaders read it: one uniform block for a group of up to four
//! wavelengths (one per texture channel), mirroring `atmo_core::reference::Medium`.

use atmo_core::AtmosphereModel;
use atmo_core::density::DensityProfile;

/// Wavelengths per table group (the channels of an rgba texture).
pub const CHANNELS: usize = 4;

/// `common.wgsl`'s `Atmosphere`. A density profile is `[kind, a, b, c]`: kind 0 none,
/// 1 exponential (`a` = scale height), 2 tent (`a, b, c` = bottom, peak, top), 3 fog
/// (`a` = depth, `b` = fall-off), all in metres.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct AtmosphereUniform {
    /// Ground radius, top radius (m), `mu_s_min`, Mie `g`.
    pub radii: [f32; 4],
    /// Aerosol layers, has Rayleigh (0/1), has ozone (0/1), channels in use.
    pub counts: [u32; 4],
    /// Solar irradiance at the top, W/(m^2 nm), per channel.
    pub solar_irradiance: [f32; 4],
    /// Ground albedo (all channels the same for now).
    pub ground_albedo: [f32; 4],
    /// Rayleigh scattering at density 1, per metre, per channel.
    pub rayleigh_scattering: [f32; 4],
    /// Rayleigh density profile.
    pub rayleigh_profile: [f32; 4],
    /// Ozone absorption at density 1, per metre, per channel.
    pub ozone_absorption: [f32; 4],
    /// Ozone density profile.
    pub ozone_profile: [f32; 4],
    /// Aerosol scattering at density 1, per layer, per channel.
    pub mie_scattering: [[f32; 4]; 4],
    /// Aerosol extinction at density 1, per layer, per channel.
    pub mie_extinction: [[f32; 4]; 4],
    /// Aerosol density profile per layer.
    pub mie_profile: [[f32; 4]; 4],
    /// The tables' axes: the ground refinement `k` of the scattering and transmittance
    /// tables' altitude axes (`ScatteringAxes::ground_refinement`, `transmittance_uv`); flags,
    /// bit 0 where the `mu_s` axis is uniform in the chord
    /// (`ScatteringAxes::mu_s_uniform_in_chord`), bit 1 where the `nu` axis spans each
    /// `(mu, mu_s)`'s range (`ScatteringAxes::nu_axis_in_range`), bit 2 where the
    /// transmittance table is read in its optical depth
    /// (`AtmosphereModel::transmittance_in_optical_depth`), bit 3 where the scattering tables
    /// are interpolated in their logarithm between altitude texels
    /// (`ScatteringAxes::altitude_interpolation_in_log`); the ground rays' axis exponent `p_0` and its height, m
    /// (`ScatteringAxes::ground_ray_exponent`, 1 for Bruneton's axis).
    pub axes: [f32; 4],
    /// More of the tables' axes: the sky rays' axis exponent `q_0`
    /// (`ScatteringAxes::sky_ray_exponent`, 1 for Bruneton's axis; its height is `axes[3]`'s),
    /// the height `H_c` over which the ground rays' half goes from uniform in the view's
    /// cosine to Bruneton's, m (`ScatteringAxes::ground_half_direction_height_m`, 0 for
    /// Bruneton's at every altitude), then zeros.
    pub sky_axes: [f32; 4],
}

/// A profile as `[kind, a, b, c]`.
pub fn encode_profile(p: &DensityProfile) -> [f32; 4] {
    match *p {
        DensityProfile::Exponential { scale_height_m } => [1.0, scale_height_m as f32, 0.0, 0.0],
        DensityProfile::Tent { bottom_m, peak_m, top_m } => [2.0, bottom_m as f32, peak_m as f32, top_m as f32],
        DensityProfile::Fog { depth_m, falloff_m } => [3.0, depth_m as f32, falloff_m as f32, 0.0],
    }
}

/// The bits of [`AtmosphereUniform::axes`]`[1]`, as `common.wgsl` reads them (its `AXIS_*`
/// constants, held to these by a unit test).
pub mod axis_flags {
    /// The `mu_s` axis uniform in the chord (`ScatteringAxes::mu_s_uniform_in_chord`).
    pub const MU_S_IN_CHORD: u32 = 1;
    /// The `nu` axis over each `(mu, mu_s)`'s range (`ScatteringAxes::nu_axis_in_range`).
    pub const NU_IN_RANGE: u32 = 2;
    /// The transmittance table read in its optical depth
    /// (`AtmosphereModel::transmittance_in_optical_depth`).
    pub const TRANSMITTANCE_IN_OPTICAL_DEPTH: u32 = 4;
    /// The scattering tables interpolated in their log along the altitude
    /// (`ScatteringAxes::altitude_interpolation_in_log`).
    pub const ALTITUDE_IN_LOG: u32 = 8;
}

/// The name of `common.wgsl`'s override that keeps or compiles out the refined axes' paths
/// ([`AtmosphereUniform::refined_axes_constant`]).
pub const REFINED_TABLE_AXES: &str = "REFINED_TABLE_AXES";

impl AtmosphereUniform {
    /// The flags of [`AtmosphereUniform::axes`]`[1]` ([`axis_flags`]).
    pub fn axis_flags(&self) -> u32 {
        self.axes[1] as u32
    }

    /// The value of `common.wgsl`'s `REFINED_TABLE_AXES` override for this atmosphere
    /// ([`AtmosphereUniform::uses_refined_axes`]), as a pipeline's constant.
    pub fn refined_axes_constant(&self) -> (&'static str, f64) {
        (REFINED_TABLE_AXES, f64::from(u8::from(self.uses_refined_axes())))
    }

    /// Whether the tables' axes or reads go beyond Bruneton's anywhere the shaders branch on
    /// them: the `mu_s` chord axis, the `nu` range, the log along the altitude (flag bits 0,
    /// 1, 3), a ground or sky rays' exponent other than 1, or a bent ground half. `false`
    /// lets a pipeline set `common.wgsl`'s `REFINED_TABLE_AXES` override to `false`
    /// ([`crate::sky::sky_constants`]), which compiles those paths out.
    pub fn uses_refined_axes(&self) -> bool {
        use axis_flags::{ALTITUDE_IN_LOG, MU_S_IN_CHORD, NU_IN_RANGE};
        self.axis_flags() & (MU_S_IN_CHORD | NU_IN_RANGE | ALTITUDE_IN_LOG) != 0
            || self.axes[2] != 1.0
            || self.sky_axes[0] != 1.0
            || self.sky_axes[1] > 0.0
    }

    /// The uniform for channels `first..first + 4` of `model` (missing channels are zero).
    pub fn from_model(model: &AtmosphereModel, first: usize) -> Self {
        let mut u: AtmosphereUniform = bytemuck::Zeroable::zeroed();
        u.radii =
            [model.radii.bottom_m as f32, model.radii.top_m as f32, model.mu_s_min as f32, model.mie_phase_g as f32];
        u.axes = [
            model.altitude_ground_refinement as f32,
            ((u32::from(model.mu_s_uniform_in_chord) * axis_flags::MU_S_IN_CHORD)
                | (u32::from(model.nu_axis_in_range) * axis_flags::NU_IN_RANGE)
                | (u32::from(model.transmittance_in_optical_depth) * axis_flags::TRANSMITTANCE_IN_OPTICAL_DEPTH)
                | (u32::from(model.altitude_interpolation_in_log) * axis_flags::ALTITUDE_IN_LOG)) as f32,
            model.ground_ray_exponent as f32,
            atmo_core::atmosphere::MU_HALF_EXPONENT_HEIGHT_M as f32,
        ];
        u.sky_axes = [model.sky_ray_exponent as f32, model.ground_half_direction_height_m as f32, 0.0, 0.0];
        let channels: Vec<_> = model.channels.iter().skip(first).take(CHANNELS).collect();
        u.counts[3] = channels.len() as u32;
        u.ground_albedo = [model.atmosphere.ground_albedo as f32; 4];
        for (k, ch) in channels.iter().enumerate() {
            let c = &ch.coefficients;
            u.solar_irradiance[k] = ch.solar_irradiance_w_m2_nm as f32;
            if let Some((b, p)) = c.rayleigh {
                u.counts[1] = 1;
                u.rayleigh_scattering[k] = b as f32;
                u.rayleigh_profile = encode_profile(&p);
            }
            if let Some((a, p)) = c.ozone {
                u.counts[2] = 1;
                u.ozone_absorption[k] = a as f32;
                u.ozone_profile = encode_profile(&p);
            }
            u.counts[0] = c.mie.len().min(4) as u32;
            for (layer, &(s, e, p)) in c.mie.iter().take(4).enumerate() {
                u.mie_scattering[layer][k] = s as f32;
                u.mie_extinction[layer][k] = e as f32;
                u.mie_profile[layer] = encode_profile(&p);
            }
        }
        u
    }
}

#[cfg(test)]
mod tests {
    use super::AtmosphereUniform;
    use atmo_core::{AtmosphereModel, Preset};

    #[test]
    fn only_an_atmosphere_with_refined_axes_keeps_their_paths() {
        for preset in Preset::ALL {
            let model = AtmosphereModel::new(&preset.atmosphere()).unwrap();
            let u = AtmosphereUniform::from_model(&model, 0);
            assert_eq!(u.uses_refined_axes(), model.atmosphere.has_thin_layer(), "{preset:?}");
        }
        // Any one of the refinements alone keeps them.
        let earth = AtmosphereModel::new(&Preset::Earth.atmosphere()).unwrap();
        let one_each: [fn(&mut AtmosphereModel); 6] = [
            |m| m.mu_s_uniform_in_chord = true,
            |m| m.nu_axis_in_range = true,
            |m| m.altitude_interpolation_in_log = true,
            |m| m.ground_ray_exponent = 0.5,
            |m| m.sky_ray_exponent = 0.5,
            |m| m.ground_half_direction_height_m = 10.0,
        ];
        for (k, set) in one_each.iter().enumerate() {
            let mut m = earth.clone();
            set(&mut m);
            assert!(AtmosphereUniform::from_model(&m, 0).uses_refined_axes(), "refinement {k}");
        }
        // The transmittance table's optical-depth read is not one of the paths compiled out.
        let mut m = earth.clone();
        m.transmittance_in_optical_depth = true;
        let u = AtmosphereUniform::from_model(&m, 0);
        assert_eq!(u.axis_flags(), super::axis_flags::TRANSMITTANCE_IN_OPTICAL_DEPTH);
        assert!(!u.uses_refined_axes());
    }

    #[test]
    fn the_shaders_axis_flags_are_the_encoders() {
        use super::axis_flags::*;
        for (name, value) in [
            ("AXIS_MU_S_IN_CHORD", MU_S_IN_CHORD),
            ("AXIS_NU_IN_RANGE", NU_IN_RANGE),
            ("AXIS_TRANSMITTANCE_IN_OPTICAL_DEPTH", TRANSMITTANCE_IN_OPTICAL_DEPTH),
            ("AXIS_ALTITUDE_IN_LOG", ALTITUDE_IN_LOG),
        ] {
            let declaration = format!("const {name}: u32 = {value}u;");
            assert!(crate::kernel::COMMON_WGSL.contains(&declaration), "common.wgsl lacks `{declaration}`");
        }
        // Every flag its own bit.
        let all = [MU_S_IN_CHORD, NU_IN_RANGE, TRANSMITTANCE_IN_OPTICAL_DEPTH, ALTITUDE_IN_LOG];
        assert!(all.iter().all(|f| f.is_power_of_two()));
        assert_eq!(all.iter().fold(0, |a, f| a | f).count_ones(), all.len() as u32);
    }
}
