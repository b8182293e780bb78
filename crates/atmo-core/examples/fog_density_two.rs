//! The fog preset's order-2 scattering density at points 5 and 20 m up a view ray (from the
//! ground, 30 deg up away from a sun 30 deg from the zenith; 550 nm), four ways: by brute
//! force (single scattering integrated on the spot in 48 x 96 directions uniform in the
//! cosine, the Mie phase exact; within 0.01% of 64 x 128), the reference's quadrature on that same light, the
//! reference's quadrature on its single-scattering tables, and read from its density table
//! (`ReferenceSettings::fast()`, or `-- ROWS` transmittance rows instead of its 32). Tells
//! the quadrature's error from the tables'.
//!
//! `cargo run -p atmo-core --release --example fog_density_two [-- ROWS]` (about 6 minutes
//! here).
use atmo_core::geometry::{distance_to_bottom_boundary, ray_intersects_ground, sun_vector, view_vector};
use atmo_core::parameterisation::{ScatteringParams, TransmittanceTableSize};
use atmo_core::pathtracer::view_cosines as angles;
use atmo_core::phase::{cornette_shanks_phase, rayleigh_phase};
use atmo_core::reference::march::MarchSettings;
use atmo_core::reference::solver::{
    GroundIrradiance, PreviousOrder, phase_convolved_incident_light, single_scattering,
};
use atmo_core::reference::transmittance::{
    DirectTransmittance, Transmittance, TransmittanceTable, optical_depth_march,
};
use atmo_core::reference::{Medium, ReferenceSettings, solve};
use atmo_core::{AtmosphereModel, Preset};
use glam::DVec3;
use rayon::prelude::*;

fn main() {
    let model = AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap();
    let media = Medium::from_model(&model);
    let c = 1;
    let m = &media[c];
    let n = media.len();
    let tt = TransmittanceTable::compute(
        &media,
        TransmittanceTableSize { width: 256, height: 128 },
        model.altitude_ground_refinement,
        &MarchSettings::steps(500),
    );
    let ss = MarchSettings { min_steps: 200, max_step_optical_depth: 0.02 };
    let bottom = m.radii.bottom_m;
    let l1 = |y: DVec3, w: DVec3, s: DVec3| -> f64 {
        let r = y.length();
        let mu = y.dot(w) / r;
        let mu_s = y.dot(s) / r;
        let nu = w.dot(s);
        let hg = ray_intersects_ground(&m.radii, r, mu);
        let p = ScatteringParams { r, mu, mu_s, nu, hits_ground: hg };
        let (lr, lm) = single_scattering(m, &tt, c, &p, &ss);
        let mut l = lr * rayleigh_phase(nu) + lm * cornette_shanks_phase(m.mie_g, nu);
        if hg {
            let d = distance_to_bottom_boundary(&m.radii, r, mu);
            let g = y + d * w;
            let mu_sg = g.normalize().dot(s);
            let e = m.solar_irradiance * tt.to_sun(c, bottom, mu_sg) * mu_sg.max(0.0);
            let tau = optical_depth_march(
                std::slice::from_ref(m),
                r,
                mu,
                d,
                &MarchSettings { min_steps: 64, max_step_optical_depth: 0.01 },
                60.0,
            )[0];
            l += (-tau).exp() * m.ground_albedo / std::f64::consts::PI * e;
        }
        l
    };
    let mut two =
        ReferenceSettings { max_orders: 2, epsilon: 0.0, extrapolate_tail: false, ..ReferenceSettings::fast() };
    if let Some(rows) = std::env::args().nth(1).and_then(|a| a.parse().ok()) {
        two.transmittance_size.height = rows;
    }
    let sol = solve(&model, &two, |_, _| {});
    let direct = DirectTransmittance {
        media: media.clone(),
        settings: MarchSettings { min_steps: 400, max_step_optical_depth: 0.02 },
    };
    let (mu, mu_s, nu) = angles(60.0, 30.0, 180.0);
    let x = DVec3::new(0.0, 0.0, bottom);
    let v = view_vector(mu, mu_s, nu).normalize();
    let s = sun_vector(mu_s);
    for t in [10.0, 40.0] {
        let y = x + t * v;
        let r = y.length();
        let k = m.at_radius(r);
        let p = ScatteringParams { r, mu: y.dot(v) / r, mu_s: y.dot(s) / r, nu: v.dot(s), hits_ground: false };
        let brute = |n_theta: usize| -> f64 {
            let n_phi = 2 * n_theta;
            let up = y / r;
            let e1 = up.cross(DVec3::X).normalize();
            let e2 = up.cross(e1);
            let dcos = 2.0 / n_theta as f64;
            let dphi = std::f64::consts::TAU / n_phi as f64;
            (0..n_theta)
                .into_par_iter()
                .map(|i| {
                    let ct = 1.0 - (i as f64 + 0.5) * dcos;
                    let st = (1.0 - ct * ct).sqrt();
                    let mut sum = 0.0;
                    for j in 0..n_phi {
                        let ph = (j as f64 + 0.5) * dphi;
                        let w = ct * up + st * (ph.cos() * e1 + ph.sin() * e2);
                        let cosang = v.dot(w);
                        let pl = k.rayleigh_scattering * rayleigh_phase(cosang)
                            + k.mie_scattering * cornette_shanks_phase(m.mie_g, cosang);
                        sum += pl * l1(y, w, s) * dcos * dphi;
                    }
                    sum
                })
                .sum()
        };
        let j_of = |ir: &[f64], im: &[f64]| k.rayleigh_scattering * ir[c] + k.mie_scattering * im[c];
        let (ir, im) = phase_convolved_incident_light(
            &media,
            sol.axes,
            &p,
            &PreviousOrder::SingleDirect(&direct),
            &GroundIrradiance::DirectSun(&direct),
            two.irradiance_size,
            &two,
        );
        let j_direct = j_of(&ir, &im);
        let prev = PreviousOrder::SingleTables { rayleigh: &sol.single_rayleigh, mie: sol.single_mie.as_ref() };
        let (ir, im) = phase_convolved_incident_light(
            &media,
            sol.axes,
            &p,
            &prev,
            &GroundIrradiance::Table(&sol.direct_irradiance),
            two.irradiance_size,
            &two,
        );
        let j_tables = j_of(&ir, &im);
        let mut out = vec![0.0; 2 * n];
        sol.incident_light.lookup_all(&m.radii, sol.axes, &p, &mut out);
        let j_lookup = j_of(&out[..n], &out[n..]);
        let brute_force = brute(48);
        println!(
            "t {t} m (h {:.1} m): brute force {brute_force:.4e}; reference quadrature on L1 direct {j_direct:.4e} ({:+.1}%), on L1 tables {j_tables:.4e} ({:+.1}%), J table lookup {j_lookup:.4e} ({:+.1}%)",
            r - bottom,
            100.0 * (j_direct / brute_force - 1.0),
            100.0 * (j_tables / brute_force - 1.0),
            100.0 * (j_lookup / brute_force - 1.0)
        );
    }
}
