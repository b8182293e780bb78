//! The fog preset's second order along one whole view ray (from the ground, 30 deg up away
//! from a sun 30 deg from the zenith; 550 nm alone, `ReferenceSettings::fast()`): the
//! order-2 density read from its table and computed by the reference's quadrature on the
//! spot (on single scattering integrated on the spot), point by point up the ray, each
//! integrated with the ray's transmittance, against the solver's own second order and the
//! path tracer's (two events minus one). Tells where along the ray the second order goes
//! wrong, or whether it is the path tracer.
//!
//! Measured with Bruneton's sky half of the `mu` axis (before `sky_ray_exponent`): the density
//! read from its table 8..19% above the quadrature on the spot over the first 200 m, the
//! ray's second order integrated on the spot within 1% of the path tracer's (7.08e-4 /
//! 7.01e-4 W/(m^2 sr nm)), read 12% high: the tables, not the quadrature nor the path tracer.
//! From 50 m 30 deg down the solver's second order also holds the ground lit by the second
//! order's sky light (see `fog_all_orders`), which the path tracer's two events do not.
//!
//! `cargo run -p atmo-core --release --example fog_view_two [-- VIEW_ZENITH_DEG AZIMUTH_DEG ALTITUDE_M]`
//! (60 180 0 by default; about 7 minutes here).
use atmo_core::geometry::sun_vector;
use atmo_core::parameterisation::ScatteringParams;
use atmo_core::pathtracer::{PathTracerSettings, radiance_at, view_cosines as angles};
use atmo_core::reference::march::MarchSettings;
use atmo_core::reference::solver::{GroundIrradiance, PreviousOrder, phase_convolved_incident_light};
use atmo_core::reference::transmittance::{DirectTransmittance, optical_depth_march};
use atmo_core::reference::{Medium, ReferenceSettings, solve};
use atmo_core::{AtmosphereModel, Preset};
use glam::DVec3;

fn main() {
    let (view_zenith, azimuth, altitude) = {
        let args: Vec<f64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
        (
            args.first().copied().unwrap_or(60.0),
            args.get(1).copied().unwrap_or(180.0),
            args.get(2).copied().unwrap_or(0.0),
        )
    };
    let model = AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap().at_wavelengths(&[550.0]);
    let media = Medium::from_model(&model);
    let m = &media[0];
    let bottom = model.radii.bottom_m;
    let order =
        |k| ReferenceSettings { max_orders: k, epsilon: 0.0, extrapolate_tail: false, ..ReferenceSettings::fast() };
    let one = solve(&model, &order(1), |_, _| {});
    let two = solve(&model, &order(2), |_, _| {});
    let direct = DirectTransmittance {
        media: media.clone(),
        settings: MarchSettings { min_steps: 100, max_step_optical_depth: 0.05 },
    };
    let (mu, mu_s, nu) = angles(view_zenith, 30.0, azimuth);
    let solver_l2 = two.radiance(bottom + altitude, mu, mu_s, nu)[0] - one.radiance(bottom + altitude, mu, mu_s, nu)[0];
    let pt = |k, seed| {
        radiance_at(
            m,
            bottom + altitude,
            mu,
            mu_s,
            nu,
            &PathTracerSettings { samples: 2_000_000, seed, max_bounces: k },
        )
    };
    let (p1, p2) = (pt(1, 3), pt(2, 4));
    let pt_l2 = p2.mean - p1.mean;
    let pt_se = (p1.std_error.powi(2) + p2.std_error.powi(2)).sqrt();
    println!("L2: solver {solver_l2:.4e}, path tracer {pt_l2:.4e} +- {pt_se:.1e}");
    let v = atmo_core::geometry::view_vector(mu, mu_s, nu).normalize();
    let s = sun_vector(mu_s);
    let x = DVec3::new(0.0, 0.0, bottom + altitude);
    // Points up the ray, dense near the observer; trapezoids on both sums.
    let n = 16;
    let ground = atmo_core::geometry::ray_intersects_ground(&model.radii, bottom + altitude, mu);
    let t_max = if ground {
        atmo_core::geometry::distance_to_bottom_boundary(&model.radii, bottom + altitude, mu)
    } else {
        600.0
    };
    let ts: Vec<f64> = (0..=n).map(|i| t_max * (i as f64 / n as f64).powi(2)).collect();
    let (mut sum_read, mut sum_spot) = (0.0, 0.0);
    let mut previous: Option<(f64, f64, f64)> = None;
    println!("from {altitude} m, view zenith {view_zenith} deg, azimuth {azimuth} deg from the sun");
    for &t in &ts {
        let y = x + t * v;
        let r = y.length();
        let p = ScatteringParams { r, mu: y.dot(v) / r, mu_s: y.dot(s) / r, nu, hits_ground: ground };
        let tau = if t > 0.0 {
            optical_depth_march(
                &media,
                bottom + altitude,
                mu,
                t,
                &MarchSettings { min_steps: 200, max_step_optical_depth: 0.01 },
                60.0,
            )[0]
        } else {
            0.0
        };
        let k = m.at_radius(r);
        let (ir, im) = phase_convolved_incident_light(
            &media,
            two.axes,
            &p,
            &PreviousOrder::SingleDirect(&direct),
            &GroundIrradiance::DirectSun(&direct),
            two.settings.irradiance_size,
            &two.settings,
        );
        let spot = k.rayleigh_scattering * ir[0] + k.mie_scattering * im[0];
        let mut out = vec![0.0; 2];
        two.incident_light.lookup_all(&model.radii, two.axes, &p, &mut out);
        let read = k.rayleigh_scattering * out[0] + k.mie_scattering * out[1];
        let tr = (-tau).exp();
        if let Some((t0, r0, s0)) = previous {
            sum_read += 0.5 * (t - t0) * (r0 + tr * read);
            sum_spot += 0.5 * (t - t0) * (s0 + tr * spot);
        }
        previous = Some((t, tr * read, tr * spot));
        println!(
            "t {t:6.1} m h {:6.1} m T {tr:.3e}: J read {read:.4e} on the spot {spot:.4e} ({:+.1}%); running integrals read {sum_read:.4e} spot {sum_spot:.4e}",
            r - bottom,
            100.0 * (read / spot - 1.0)
        );
    }
    println!("L2: J read integrated {sum_read:.4e}, J on the spot integrated {sum_spot:.4e}");
    println!(
        "L1: solver {:.4e}, path tracer {:.4e} +- {:.1e}",
        one.radiance(bottom + altitude, mu, mu_s, nu)[0],
        p1.mean,
        p1.std_error
    );
}
