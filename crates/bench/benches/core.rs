//! Benchmarks of atmo-core's hot functions: the table mappings a renderer evaluates per
//! sample, and the spectral-to-colour conversion.

use atmo_core::colour::{SpectralShape, SpectralToColour};
use atmo_core::parameterisation::{
    ScatteringAxes, ScatteringParams, ScatteringTableSize, scattering_params, scattering_uvwz,
};
use atmo_core::spectrum::spectral_wavelengths;
use atmo_core::{Atmosphere, AtmosphereModel};
use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;

fn mappings(c: &mut Criterion) {
    let a = Atmosphere::earth();
    let radii = a.radii();
    let axes = ScatteringAxes::uniform(a.mu_s_min());
    let size = ScatteringTableSize::default();
    let p = ScatteringParams { r: radii.bottom_m + 1500.0, mu: 0.2, mu_s: 0.3, nu: 0.1, hits_ground: false };
    c.bench_function("scattering_uvwz", |b| b.iter(|| scattering_uvwz(&radii, size, axes, black_box(&p))));
    let uvwz = scattering_uvwz(&radii, size, axes, &p);
    c.bench_function("scattering_params", |b| b.iter(|| scattering_params(&radii, size, axes, black_box(uvwz))));
}

fn colour(c: &mut Criterion) {
    let w = spectral_wavelengths(48);
    c.bench_function("spectral_to_colour_new_48", |b| {
        b.iter(|| SpectralToColour::new(black_box(&w), SpectralShape::Linear))
    });
    let map = SpectralToColour::new(&w, SpectralShape::Linear);
    let radiance = vec![0.01; 48];
    c.bench_function("srgb_linear_48", |b| b.iter(|| map.srgb_linear(black_box(&radiance))));
    c.bench_function("atmosphere_model_new_48", |b| {
        let mut a = Atmosphere::earth();
        a.wavelengths_nm = w.clone();
        b.iter(|| AtmosphereModel::new(black_box(&a)).unwrap())
    });
}

criterion_group!(benches, mappings, colour, reference);
criterion_main!(benches);

/// The CPU reference: a full solve at the `fast` settings, one direct radiance evaluation,
/// the path tracer at 20 000 paths, and one order of the fog with every sun and with a band.
fn reference(c: &mut Criterion) {
    use atmo_core::pathtracer::{PathTracerSettings, radiance_at};
    use atmo_core::reference::{Medium, ReferenceSettings, solve};
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let mut group = c.benchmark_group("reference");
    group.sample_size(10);
    group.bench_function("solve_fast", |b| b.iter(|| solve(black_box(&model), &ReferenceSettings::fast(), |_, _| {})));
    let solution = solve(&model, &ReferenceSettings::fast(), |_, _| {});
    let r = solution.radii().bottom_m;
    group.bench_function("radiance_direct", |b| b.iter(|| solution.radiance(black_box(r), 0.3, 0.5, 0.2)));
    let medium = Medium::from_model(&model)[1];
    let settings = PathTracerSettings { samples: 20_000, ..Default::default() };
    group.bench_function("pathtrace_20k", |b| b.iter(|| radiance_at(&medium, black_box(r), 0.3, 0.5, 0.2, &settings)));
    // One order of the fog preset (550 nm, `fast()`), every sun against a band of suns 27..33
    // deg from the zenith (13 of 64 `mu_s` columns: README, "A band of suns").
    let fog = AtmosphereModel::new(&atmo_core::Preset::Fog.atmosphere()).unwrap().at_wavelengths(&[550.0]);
    for (name, band) in [("fog_order_every_sun", None), ("fog_order_sun_band_27_33", Some([27.0, 33.0]))] {
        let settings = ReferenceSettings { sun_zenith_band_deg: band, ..ReferenceSettings::fast() };
        let mut solver = atmo_core::reference::OrdersSolver::new(&fog, &settings);
        solver.add_order();
        group.bench_function(name, |b| b.iter(|| black_box(solver.clone()).add_order()));
    }
    group.finish();
}
