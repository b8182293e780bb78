//! How far a single-scattering table layout is from the ray integrated on the spot: the
//! table's single scattering (phase functions applied) against a march of 2000 steps, as
//! normalised RMS over the 9 x 9 directions of the GPU-vs-reference test (sky hemisphere
//! from 0 m and 10 km, the planet below from 1000 km), suns -6..90 deg, standard Earth.
//!
//! `cargo run -p atmo-core --release --example single_scattering_layout -- R MU MU_S NU STEPS`
//! (default `16 128 64 8 50`, the GPU default preset's; Bruneton's is `32 128 32 8 50`).
//! Measured: Bruneton's layout 10.4% at -6 deg from the ground; 16 x 128 x 64 x 8 2.3%, and
//! the noon sky 0.1% with Simpson's rule (1.7% with the trapezoid's).

use atmo_core::geometry::{move_to_atmosphere_entry, ray_intersects_ground};
use atmo_core::parameterisation::{ScatteringParams, ScatteringTableSize, TransmittanceTableSize};
use atmo_core::phase::{cornette_shanks_phase, rayleigh_phase};
use atmo_core::place::direction_from_zenith_azimuth;
use atmo_core::reference::Medium;
use atmo_core::reference::march::MarchSettings;
use atmo_core::reference::solver::{single_scattering, single_scattering_tables};
use atmo_core::reference::transmittance::TransmittanceTable;
use atmo_core::{Atmosphere, AtmosphereModel};

fn main() {
    let args: Vec<u32> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let [r, mu, mu_s, nu, steps] = <[u32; 5]>::try_from(args).unwrap_or([16, 128, 64, 8, 50]);
    let size = ScatteringTableSize { r, mu, mu_s, nu };
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let media = Medium::from_model(&model);
    let axes = model.scattering_axes();
    let transmittance = TransmittanceTable::compute(
        &media,
        TransmittanceTableSize { width: 256, height: 64 },
        model.altitude_ground_refinement,
        &MarchSettings::steps(500),
    );
    let (rayleigh, mie) =
        single_scattering_tables(&media, &transmittance, size, axes, &MarchSettings::steps(steps as usize));
    let fine = MarchSettings { min_steps: 2000, max_step_optical_depth: 0.005 };
    let radii = media[0].radii;
    let n = media.len();
    let elevations = [-6.0f64, -3.0, 0.0, 2.0, 5.0, 10.0, 30.0, 60.0, 90.0];
    println!("{r} x {mu} x {mu_s} x {nu}, {steps} steps; normalised RMS (%) for suns {elevations:?} deg");
    for altitude_m in [0.0, 10_000.0, 1_000_000.0] {
        print!("{altitude_m:>9} m:");
        for elevation in elevations {
            let sun = direction_from_zenith_azimuth(90.0 - elevation, 150.0);
            let (mut diff2, mut ref2) = (0.0, 0.0);
            for i in 0..9 {
                for j in 0..9 {
                    let z = 5.0 + 10.0 * i as f64;
                    let z = if altitude_m > 100e3 { 180.0 - z } else { z };
                    let v = direction_from_zenith_azimuth(z, 40.0 * j as f64);
                    let nu = v.dot(sun);
                    let Some((r, mu, mu_s, _)) =
                        move_to_atmosphere_entry(&radii, radii.bottom_m + altitude_m, v.z, sun.z, nu)
                    else {
                        continue;
                    };
                    let p = ScatteringParams { r, mu, mu_s, nu, hits_ground: ray_intersects_ground(&radii, r, mu) };
                    let (mut table_r, mut table_m) = (vec![0.0; n], vec![0.0; n]);
                    rayleigh.lookup_all(&radii, axes, &p, &mut table_r);
                    if let Some(m) = &mie {
                        m.lookup_all(&radii, axes, &p, &mut table_m);
                    }
                    for c in 0..n {
                        let (pr, pm) = (rayleigh_phase(nu), cornette_shanks_phase(media[c].mie_g, nu));
                        let (lr, lm) = single_scattering(&media[c], &transmittance, c, &p, &fine);
                        let exact = lr * pr + lm * pm;
                        diff2 += (table_r[c] * pr + table_m[c] * pm - exact).powi(2);
                        ref2 += exact * exact;
                    }
                }
            }
            print!(" {:.2}", 100.0 * (diff2 / ref2).sqrt());
        }
        println!();
    }
}
