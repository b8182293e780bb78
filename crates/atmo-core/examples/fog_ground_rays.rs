//! The fog preset's single scattering read from a table (`ReferenceSettings::fast()`'s
//! 32 x 64 x 64 x 8, 550 nm) against the ray integrated on the spot (2000 steps), from 0.5 m
//! to 110 m up, for directions from 80 deg above to 89 deg below the horizon (sun 30 deg
//! from the zenith, 90 deg in azimuth): how well the `mu` axis resolves the rays that meet
//! the ground. With Bruneton's axis (uniform in the distance to the ground) the rays 3..30
//! deg down from 4..110 m came out 20..62% dark; with the fog's ground-ray exponent
//! (`Atmosphere::ground_ray_exponent`) within 3% from 4 m up. `--bruneton` sets
//! Bruneton's axis, `--drawn` the ground-ray exponent without the half bent towards the
//! view's cosine near the ground (`Atmosphere::ground_half_direction_height_m`),
//! `--linear-altitude` the table read linearly between altitude texels instead of in the
//! logarithm (`ScatteringAxes::altitude_interpolation_in_log`). The heights 7, 10, 14 and
//! 35 m lie between the altitude texels, where the views 10..89 deg down read 8..13% dark
//! in the logarithm (7..14 m) and up to 23% bright linearly (README, "Fog", "Not fixed").
//!
//! `cargo run -p atmo-core --release --example fog_ground_rays [-- --bruneton | --drawn | --linear-altitude]`
use atmo_core::geometry::ray_intersects_ground;
use atmo_core::parameterisation::{ScatteringParams, ScatteringTableSize, TransmittanceTableSize};
use atmo_core::reference::Medium;
use atmo_core::reference::march::MarchSettings;
use atmo_core::reference::solver::{single_scattering, single_scattering_tables};
use atmo_core::reference::transmittance::TransmittanceTable;
use atmo_core::{AtmosphereModel, Preset};

fn main() {
    let model = AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap();
    let media = Medium::from_model(&model);
    let mut axes = model.scattering_axes();
    let flag = |name: &str| std::env::args().any(|a| a == name);
    if flag("--bruneton") || flag("--drawn") {
        axes.ground_half_direction_height_m = 0.0;
    }
    if flag("--linear-altitude") {
        axes.altitude_interpolation_in_log = false;
    }
    if flag("--bruneton") {
        axes.ground_ray_exponent = 1.0;
    }
    let transmittance = TransmittanceTable::compute(
        &media,
        TransmittanceTableSize { width: 128, height: 32 },
        model.altitude_ground_refinement,
        &MarchSettings::steps(200),
    );
    let size = ScatteringTableSize { r: 32, mu: 64, mu_s: 64, nu: 8 };
    let (rayleigh, mie) = single_scattering_tables(&media, &transmittance, size, axes, &MarchSettings::steps(50));
    let mie = mie.unwrap();
    let fine = MarchSettings { min_steps: 2000, max_step_optical_depth: 0.005 };
    let radii = media[0].radii;
    let n = media.len();
    let c = 1;
    let mu_s = 30f64.to_radians().cos();
    for h in [0.5, 4.0, 7.0, 10.0, 14.0, 20.0, 35.0, 52.0, 110.0] {
        let r = radii.bottom_m + h;
        println!("altitude {h} m");
        for elev in [80.0, 30.0, 10.0, 3.0, 1.0, 0.3, -0.3, -1.0, -3.0, -10.0, -30.0, -60.0, -89.0f64] {
            let mu = elev.to_radians().sin();
            let nu = mu * mu_s; // azimuth 90 deg: nu = mu mu_s
            let p = ScatteringParams { r, mu, mu_s, nu, hits_ground: ray_intersects_ground(&radii, r, mu) };
            let (mut tr, mut tm) = (vec![0.0; n], vec![0.0; n]);
            rayleigh.lookup_all(&radii, axes, &p, &mut tr);
            mie.lookup_all(&radii, axes, &p, &mut tm);
            let (lr, lm) = single_scattering(&media[c], &transmittance, c, &p, &fine);
            println!(
                "  elev {elev:>6}: mie table {:.4e} direct {:.4e} ({:+.1}%), rayleigh {:+.1}%",
                tm[c],
                lm,
                100.0 * (tm[c] / lm - 1.0),
                100.0 * (tr[c] / lr - 1.0)
            );
        }
    }
}
