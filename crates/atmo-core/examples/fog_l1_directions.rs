//! The fog preset's single scattering read from a table (`-- R MU MU_S NU`, default
//! `fast()`'s 32 x 64 x 64 x 8; 550 nm) against the ray integrated on the spot, in directions
//! all round a point 5 m up (sun 30 deg from the zenith; 72 x 24 directions), and the error
//! weighted as the order-2 scattering density towards 30 deg up away from the sun weighs
//! it, per band of elevation.
//!
//! `cargo run -p atmo-core --release --example fog_l1_directions [-- R MU MU_S NU]`
use atmo_core::geometry::{ray_intersects_ground, sun_vector};
use atmo_core::parameterisation::{ScatteringParams, ScatteringTableSize, TransmittanceTableSize};
use atmo_core::phase::{cornette_shanks_phase, rayleigh_phase};
use atmo_core::reference::Medium;
use atmo_core::reference::march::MarchSettings;
use atmo_core::reference::solver::{single_scattering, single_scattering_tables};
use atmo_core::reference::transmittance::TransmittanceTable;
use atmo_core::{AtmosphereModel, Preset};
use glam::DVec3;

fn main() {
    let args: Vec<u32> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let [r_n, mu_n, mu_s_n, nu_n] = <[u32; 4]>::try_from(args).unwrap_or([32, 64, 64, 8]);
    let model = AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap();
    let media = Medium::from_model(&model);
    let axes = model.scattering_axes();
    let tt = TransmittanceTable::compute(
        &media,
        TransmittanceTableSize { width: 128, height: 32 },
        model.altitude_ground_refinement,
        &MarchSettings::steps(200),
    );
    let size = ScatteringTableSize { r: r_n, mu: mu_n, mu_s: mu_s_n, nu: nu_n };
    let (rayleigh, mie) = single_scattering_tables(&media, &tt, size, axes, &MarchSettings::steps(50));
    let mie = mie.unwrap();
    let fine = MarchSettings { min_steps: 1000, max_step_optical_depth: 0.01 };
    let radii = media[0].radii;
    let n = media.len();
    let c = 1;
    let m = &media[c];
    let s = sun_vector(30f64.to_radians().cos());
    let v = DVec3::new(-(60f64.to_radians().sin()), 0.0, 60f64.to_radians().cos()); // 30 deg up, away from the sun (sun in +x)
    let r = radii.bottom_m + 5.0;
    let k = m.at_radius(r);
    let (mut wsum_err, mut wsum) = (0.0, 0.0);
    let mut bands = vec![];
    for i in 0..72 {
        let elev = -90.0 + 2.5 * (i as f64 + 0.5);
        let (mut band_err, mut band_err_abs, mut band_exact) = (0.0, 0.0f64, 0.0);
        for j in 0..24 {
            let (e, a) = (f64::to_radians(elev), f64::to_radians(15.0 * j as f64 + 7.5));
            let w = DVec3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin());
            let nu = w.dot(s);
            let p = ScatteringParams { r, mu: w.z, mu_s: s.z, nu, hits_ground: ray_intersects_ground(&radii, r, w.z) };
            let (mut tr, mut tm) = (vec![0.0; n], vec![0.0; n]);
            rayleigh.lookup_all(&radii, axes, &p, &mut tr);
            mie.lookup_all(&radii, axes, &p, &mut tm);
            let (lr, lm) = single_scattering(m, &tt, c, &p, &fine);
            let (pr, pm) = (rayleigh_phase(nu), cornette_shanks_phase(m.mie_g, nu));
            let (table, exact) = (tr[c] * pr + tm[c] * pm, lr * pr + lm * pm);
            let cos = v.dot(w);
            let weight = (k.rayleigh_scattering * rayleigh_phase(cos)
                + k.mie_scattering * cornette_shanks_phase(m.mie_g, cos))
                * e.cos();
            band_err += weight * (table - exact);
            band_exact += weight * exact;
            band_err_abs = band_err_abs.max((table / exact - 1.0).abs());
        }
        wsum_err += band_err;
        wsum += band_exact;
        bands.push((elev, band_err, band_exact, band_err_abs));
    }
    for (elev, err, exact, worst) in bands {
        println!(
            "elev {elev:>6.2}: share of the density {:6.2}%, its error {:+6.2}% of the density (worst direction {:.1}%)",
            100.0 * exact / wsum,
            100.0 * err / wsum,
            100.0 * worst
        );
    }
    println!("weighted: {:+.2}%", 100.0 * wsum_err / wsum);
}
