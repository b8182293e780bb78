//! The fog preset's phase-convolved incident light (the scattering density over its local
//! scattering coefficients) read from the density table between its altitude rows, in the
//! logarithm (the fog's read) and linearly, against the same quadrature on the previous order's
//! light computed on the spot at that altitude: order 2 on single scattering integrated on the
//! view rays, orders 3+ on the previous order's density table marched along each of the
//! density's directions (the ground's reflection added where they meet it). On the rows it
//! measures the table's read in `(mu, nu)` alone; between them, the read in the altitude,
//! which every march of the next order takes through the fog. Where it reads low, light is
//! lost between two orders (`--example fog_energy_balance` finds the reference's loss at the
//! fog's top, 52..197 m).
//!
//! `ReferenceSettings::fast()`, 550 nm, sun 30° from the zenith.
//! `cargo run -p atmo-core --release --example fog_density_between_rows [-- K]` (orders 2..K,
//! K = 5 by default; order 2 about 15 minutes here, each further order 2..3); `FIRST=n`
//! skips the comparison of orders below `n`.
use atmo_core::geometry::{distance_to_bottom_boundary, ray_intersects_ground, sun_vector, view_vector};
use atmo_core::parameterisation::{ScatteringAxes, ScatteringParams, irradiance_uv};
use atmo_core::pathtracer::view_cosines as angles;
use atmo_core::phase::{cornette_shanks_phase, rayleigh_phase};
use atmo_core::reference::solver::{
    GROUND_RAY_MARCH, GROUND_RAY_TAU_STOP, OrderTables, PreviousOrder, density_directions, multiple_scattering_at,
    next_order, single_scattering,
};
use atmo_core::reference::table::{Table2, Table4};
use atmo_core::reference::transmittance::optical_depth_march;
use atmo_core::reference::{Medium, ReferenceSettings, ReferenceSolution, solve};
use atmo_core::{AtmosphereModel, Preset};
use glam::DVec3;
use std::f64::consts::PI;

/// The sun's zenith angle, degrees.
const SUN_ZENITH_DEG: f64 = 30.0;

/// The previous order's radiance at radius `r` along each direction of the density's
/// quadrature there, computed on the spot: single scattering integrated (`incident` None) or
/// the previous density table marched, plus the ground's reflection of `irradiance`.
fn field_on_the_spot(
    solution: &ReferenceSolution,
    settings: &ReferenceSettings,
    r: f64,
    incident: Option<&Table4>,
    irradiance: &Table2,
) -> Vec<(DVec3, f64, f64)> {
    let medium = &solution.media[0];
    let radii = medium.radii;
    let sun = sun_vector(SUN_ZENITH_DEG.to_radians().cos());
    let direct = solution.direct_transmittance();
    density_directions(&radii, r, settings.density_directions)
        .into_iter()
        .map(|d| {
            let w = d.direction;
            let hits_ground = ray_intersects_ground(&radii, r, w.z);
            let p = ScatteringParams { r, mu: w.z, mu_s: sun.z, nu: w.dot(sun), hits_ground };
            let mut radiance = match incident {
                Some(table) => multiple_scattering_at(
                    &solution.media,
                    solution.axes,
                    &p,
                    table,
                    &settings.multiple_scattering_march,
                )[0],
                None => {
                    let (rayleigh, mie) = single_scattering(medium, &direct, 0, &p, &settings.direct_march);
                    rayleigh * rayleigh_phase(p.nu) + mie * cornette_shanks_phase(medium.mie_g, p.nu)
                }
            };
            if hits_ground {
                // T to the ground marched as the solver's incident field marches it.
                let distance = distance_to_bottom_boundary(&radii, r, w.z);
                let tau = optical_depth_march(
                    std::slice::from_ref(medium),
                    r,
                    w.z,
                    distance,
                    &GROUND_RAY_MARCH,
                    GROUND_RAY_TAU_STOP,
                )[0];
                let normal = (DVec3::Z * r + w * distance) / radii.bottom_m;
                let uv =
                    irradiance_uv(&radii, settings.irradiance_size, radii.bottom_m, normal.dot(sun).clamp(-1.0, 1.0));
                radiance += (-tau).exp() * medium.ground_albedo / PI * irradiance.sample(uv, 0);
            }
            (w, d.solid_angle_sr, radiance)
        })
        .collect()
}

fn main() {
    let k: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(5);
    let first: usize = std::env::var("FIRST").ok().and_then(|v| v.parse().ok()).unwrap_or(2);
    let model = AtmosphereModel::new(&Preset::Fog.atmosphere()).unwrap().at_wavelengths(&[550.0]);
    let media = Medium::from_model(&model);
    let medium = &media[0];
    let settings =
        ReferenceSettings { max_orders: 1, epsilon: 0.0, extrapolate_tail: false, ..ReferenceSettings::fast() };
    let solution = solve(&model, &settings, |_, _| {});
    let axes = solution.axes;
    let linear = ScatteringAxes { altitude_interpolation_in_log: false, ..axes };
    let radii = model.radii;
    // The fog's rows at fast(): 0, 4, 20, 52, 109, 197 m.
    let heights = [1.0, 2.0, 10.0, 20.0, 35.0, 52.0, 80.0, 150.0];
    let views = [
        ("1 deg up", 89.0, 90.0),
        ("30 deg up away", 60.0, 180.0),
        ("zenith", 0.0, 0.0),
        ("5 deg down", 95.0, 90.0),
        ("30 deg down", 120.0, 90.0),
    ];
    let mut previous_multiple: Option<Table4> = None;
    let mut previous_incident: Option<Table4> = None;
    let mut previous_irradiance = solution.direct_irradiance.clone();
    for order in 2..=k {
        let previous = match &previous_multiple {
            None => {
                PreviousOrder::SingleTables { rayleigh: &solution.single_rayleigh, mie: solution.single_mie.as_ref() }
            }
            Some(table) => PreviousOrder::Multiple(table),
        };
        let OrderTables { incident_light, multiple_scattering, indirect_irradiance } =
            next_order(&media, axes, &previous, &previous_irradiance, &settings);
        if order >= first {
            println!("order {order}: the density read in the log / linearly against the quadrature on the spot, %");
            let mut lines: Vec<String> = views.iter().map(|v| format!("  {:>15}:", v.0)).collect();
            for h in heights {
                let r = radii.bottom_m + h;
                let k = medium.at_radius(r);
                let field =
                    field_on_the_spot(&solution, &settings, r, previous_incident.as_ref(), &previous_irradiance);
                for (line, &(_, view_zenith, azimuth)) in lines.iter_mut().zip(&views) {
                    let (mu, mu_s, nu) = angles(view_zenith, SUN_ZENITH_DEG, azimuth);
                    let v = view_vector(mu, mu_s, nu).normalize();
                    // Each phase function normalised by the quadrature's own integral, as the solver's.
                    let [mut rayleigh, mut rayleigh_norm, mut mie, mut mie_norm] = [0.0; 4];
                    for &(w, solid_angle, l) in &field {
                        let (pr, pm) = (rayleigh_phase(v.dot(w)), cornette_shanks_phase(medium.mie_g, v.dot(w)));
                        rayleigh += pr * l * solid_angle;
                        rayleigh_norm += pr * solid_angle;
                        mie += pm * l * solid_angle;
                        mie_norm += pm * solid_angle;
                    }
                    let truth = k.rayleigh_scattering * rayleigh / rayleigh_norm + k.mie_scattering * mie / mie_norm;
                    let p = ScatteringParams { r, mu, mu_s, nu, hits_ground: ray_intersects_ground(&radii, r, mu) };
                    let read = |axes: ScatteringAxes| {
                        let mut out = vec![0.0; 2];
                        incident_light.lookup_all(&radii, axes, &p, &mut out);
                        (k.rayleigh_scattering * out[0] + k.mie_scattering * out[1]) / truth - 1.0
                    };
                    let (in_log, linearly) = (read(axes), read(linear));
                    *line += &format!(" {h}m {:+.2}/{:+.2}", 100.0 * in_log, 100.0 * linearly);
                }
            }
            lines.iter().for_each(|line| println!("{line}"));
        }
        previous_multiple = Some(multiple_scattering);
        previous_incident = Some(incident_light);
        previous_irradiance = indirect_irradiance;
    }
}
