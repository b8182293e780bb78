use super::*;
use crate::atmosphere::{Atmosphere, Rayleigh};
use crate::density::DensityProfile;

fn tiny() -> ReferenceSettings {
    ReferenceSettings { max_orders: 4, ..ReferenceSettings::coarse() }
}

/// Small fog tables (`size` for single scattering and orders 2+, 32 x 8 irradiance texels)
/// for the suns 27..33° and exactly `max_orders` orders, no tail.
fn small_fog_settings(size: ScatteringTableSize, max_orders: usize) -> ReferenceSettings {
    ReferenceSettings {
        scattering_size: size,
        multiple_scattering_size: size,
        irradiance_size: IrradianceTableSize { width: 32, height: 8 },
        sun_zenith_band_deg: Some([27.0, 33.0]),
        max_orders,
        epsilon: 0.0,
        extrapolate_tail: false,
        ..ReferenceSettings::coarse()
    }
}

/// The sums of `|a / reference - 1|` and `|b / reference - 1|` over five fog views (sun 30°
/// from the zenith), each view's pair printed as `labels`.
fn errors_over_fog_views(
    reference: &ReferenceSolution,
    [a, b]: [&ReferenceSolution; 2],
    labels: [&str; 2],
) -> (f64, f64) {
    let mu_s = 30f64.to_radians().cos();
    let r = reference.radii().bottom_m;
    let (mut error_a, mut error_b) = (0.0, 0.0);
    for (altitude, mu, nu) in
        [(0.0, 1.0, mu_s), (0.0, 0.0, 0.0), (0.0, 0.5, 0.0), (0.0, 0.7, 0.95), (50.0, -0.5, -0.866)]
    {
        let [x, y, z] = [reference, a, b].map(|s| s.radiance(r + altitude, mu, mu_s, nu)[0]);
        let (ea, eb) = (y / x - 1.0, z / x - 1.0);
        eprintln!("{altitude} m mu {mu}: {} {:+.2}%, {} {:+.2}%", labels[0], 100.0 * ea, labels[1], 100.0 * eb);
        error_a += ea.abs();
        error_b += eb.abs();
    }
    (error_a, error_b)
}

fn earth_media() -> Vec<Medium> {
    Medium::from_model(&AtmosphereModel::new(&Atmosphere::earth()).unwrap())
}

#[test]
fn cornette_shanks_shape_is_proportional_to_the_phase_function() {
    let ratio = cornette_shanks_shape(0.8, 0.3) / cornette_shanks_phase(0.8, 0.3);
    for cos in [-1.0, -0.2, 0.5, 0.99] {
        assert!((cornette_shanks_shape(0.8, cos) / cornette_shanks_phase(0.8, cos) / ratio - 1.0).abs() < 1e-12);
    }
}

#[test]
fn thin_rayleigh_single_scattering_matches_an_independent_integral() {
    // Rayleigh only, densities scaled down 1000 x: transmittance is 1 to 1e-4, so
    // L = E P_R(nu) β ∫ ρ(h(y)) dy, the integral by a 200 000-point Simpson rule.
    let mut a = Atmosphere::earth();
    a.mie = None;
    a.ozone = None;
    a.rayleigh = Some(Rayleigh {
        scattering_per_m_at_550nm: 1.24062e-6 / 0.55f64.powi(4) / 1000.0,
        wavelength_exponent: 4.0,
        density: DensityProfile::Exponential { scale_height_m: 8000.0 },
    });
    let media = Medium::from_model(&AtmosphereModel::new(&a).unwrap());
    let settings = ReferenceSettings::default();
    let direct = DirectTransmittance { media: media.clone(), settings: settings.direct_march };
    let radii = media[0].radii;
    for (altitude, mu, mu_s, nu) in
        [(0.0, 1.0, 0.5, 0.5), (0.0, 0.1, 0.8, 0.2), (5000.0, 0.5, 0.0, -0.3), (20_000.0, -0.2, 0.9, 0.0)]
    {
        let r = radii.bottom_m + altitude;
        let hits_ground = ray_intersects_ground(&radii, r, mu);
        let p = ScatteringParams { r, mu, mu_s, nu, hits_ground };
        for (c, m) in media.iter().enumerate() {
            let (rayleigh, mie) = single_scattering(m, &direct, c, &p, &settings.direct_march);
            assert_eq!(mie, 0.0);
            let length = distance_to_nearest_boundary(&radii, r, mu, hits_ground);
            let n = 200_000;
            let h = length / n as f64;
            let density = |y: f64| m.at_radius(crate::geometry::radius_along_ray(r, mu, y)).rayleigh_scattering;
            let mut simpson = density(0.0) + density(length);
            for i in 1..n {
                simpson += density(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
            }
            let expected = m.solar_irradiance * simpson * h / 3.0;
            assert!((rayleigh / expected - 1.0).abs() < 5e-3, "{altitude} {mu} c{c}: {rayleigh} vs {expected}");
        }
    }
}

#[test]
fn table_and_direct_single_scattering_agree() {
    let media = earth_media();
    let settings = ReferenceSettings::fast();
    let table = TransmittanceTable::compute(&media, settings.transmittance_size, 0.0, &settings.transmittance_march);
    let size = ScatteringTableSize { r: 8, mu: 16, mu_s: 8, nu: 4 };
    let axes = ScatteringAxes::uniform(Atmosphere::earth().mu_s_min());
    let (rayleigh, mie) = single_scattering_tables(&media, &table, size, axes, &settings.single_scattering_march);
    let mie = mie.expect("Earth has aerosols");
    let direct = DirectTransmittance { media: media.clone(), settings: settings.direct_march };
    let radii = media[0].radii;
    let mut worst: f64 = 0.0;
    for (x, y, z) in [(5, 40 % 16, 3), (9, 12, 5), (30, 9, 1), (2, 14, 7)] {
        let p = scattering_texel_params(&radii, size, axes, [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5]);
        for c in 0..3 {
            let (lr, lm) = single_scattering(&media[c], &direct, c, &p, &settings.direct_march);
            let (tr, tm) = (rayleigh.get(x, y, z, c), mie.get(x, y, z, c));
            if lr > 1e-6 {
                worst = worst.max((tr / lr - 1.0).abs());
            }
            if lm > 1e-6 {
                worst = worst.max((tm / lm - 1.0).abs());
            }
        }
    }
    assert!(worst < 0.03, "table vs direct single scattering: {worst}");
}

#[test]
fn direct_irradiance_is_sun_times_transmittance_times_cosine() {
    let media = earth_media();
    let direct = DirectTransmittance { media: media.clone(), settings: MarchSettings::steps(200) };
    let size = IrradianceTableSize { width: 16, height: 4 };
    let t = direct_irradiance_table(&media, &direct, size);
    let (r, mu_s) = irradiance_r_mu_s(&media[0].radii, size, [15.5 / 16.0, 0.5 / 4.0]);
    let want = media[1].solar_irradiance * direct.to_sun(1, r, mu_s) * mu_s;
    assert!((t.get(15, 0, 1) / want - 1.0).abs() < 1e-12);
    assert_eq!(t.get(0, 0, 1), 0.0, "sun below the horizon");
}

#[test]
fn indirect_irradiance_of_a_uniform_sky_is_pi_times_radiance() {
    // A multiple-scattering table holding 1 everywhere: E = ∫ 1 cos θ dω = π.
    let media = earth_media();
    let size = ScatteringTableSize { r: 4, mu: 8, mu_s: 4, nu: 4 };
    let mut ones = Table4::zeros(size, 3);
    ones.data.iter_mut().for_each(|x| *x = 1.0);
    let e = indirect_irradiance_table(
        &media,
        ScatteringAxes::uniform(-0.5),
        &PreviousOrder::Multiple(&ones),
        IrradianceTableSize { width: 4, height: 2 },
        [16, 64],
        &MarchSettings::steps(10),
    );
    assert!(e.data.iter().all(|&x| (x / PI - 1.0).abs() < 2e-3), "{:?}", &e.data[..3]);
}

#[test]
fn scattering_density_of_a_uniform_field_is_the_scattering_coefficient_times_it() {
    // Uniform incident light L = 1 and no ground: I_R = I_M = 1 exactly (normalised
    // convolution), so J = β_R + β_M^s.
    let media = earth_media();
    let size = ScatteringTableSize { r: 4, mu: 8, mu_s: 4, nu: 4 };
    let mut ones = Table4::zeros(size, 3);
    ones.data.iter_mut().for_each(|x| *x = 1.0);
    let mut black = Atmosphere::earth();
    black.ground_albedo = 0.0;
    let media_black: Vec<Medium> = media.iter().map(|m| Medium { ground_albedo: 0.0, ..*m }).collect();
    let settings = ReferenceSettings::fast();
    let direct = DirectTransmittance { media: media_black.clone(), settings: settings.direct_march };
    let p = ScatteringParams { r: media[0].radii.bottom_m + 3000.0, mu: 0.3, mu_s: 0.4, nu: 0.1, hits_ground: false };
    let (ir, im) = phase_convolved_incident_light(
        &media_black,
        ScatteringAxes::uniform(black.mu_s_min()),
        &p,
        &PreviousOrder::Multiple(&ones),
        &GroundIrradiance::DirectSun(&direct),
        settings.irradiance_size,
        &settings,
    );
    for c in 0..3 {
        assert!((ir[c] - 1.0).abs() < 1e-9 && (im[c] - 1.0).abs() < 1e-9, "{ir:?} {im:?}");
        let k = media[c].at_radius(p.r);
        assert!(
            (scattering_density(&media[c], p.r, ir[c], im[c]) - (k.rayleigh_scattering + k.mie_scattering)).abs()
                < 1e-18
        );
    }
}

#[test]
fn direct_order_two_density_matches_the_table_one() {
    // J_2 at a texel from the tables against J_2 with single scattering integrated on the spot.
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let settings = ReferenceSettings { max_orders: 2, ..tiny() };
    let solution = solve(&model, &settings, |_, _| {});
    let size = settings.multiple_scattering_size;
    let (x, y, z) = (6, 11, 2);
    let p = scattering_texel_params(
        &solution.radii(),
        size,
        solution.axes,
        [x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5],
    );
    let direct = solution.direct_transmittance();
    let (ir, _) = phase_convolved_incident_light(
        &solution.media,
        solution.axes,
        &p,
        &PreviousOrder::SingleDirect(&direct),
        &GroundIrradiance::DirectSun(&direct),
        settings.irradiance_size,
        &settings,
    );
    for (c, want) in ir.iter().enumerate() {
        let got = solution.incident_light.get(x, y, z, c);
        assert!((got / want - 1.0).abs() < 0.05, "c{c}: table {got} direct {want}");
    }
}

#[test]
fn orders_converge_and_are_reported() {
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let mut seen = Vec::new();
    let s = solve(&model, &ReferenceSettings { max_orders: 30, epsilon: 1e-2, ..tiny() }, |o, f| seen.push((o, f)));
    assert!(s.converged);
    assert_eq!(s.orders_used, seen.last().unwrap().0);
    assert_eq!(s.order_fractions.len(), s.orders_used - 1);
    assert!(*s.order_fractions.last().unwrap() < 1e-2);
    assert!(s.order_fractions.windows(2).all(|w| w[1] < w[0]), "each order adds less: {:?}", s.order_fractions);
    assert!(s.single_mie.is_some());
}

#[test]
fn a_stepped_solver_stops_where_separate_solves_do() {
    // One series taken at two stopping points gives the two solves' solutions value for value.
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let early = ReferenceSettings { max_orders: 30, epsilon: 3e-2, ..tiny() };
    let late = ReferenceSettings { epsilon: 3e-3, extrapolate_tail: false, ..early };
    let mut solver = OrdersSolver::new(&model, &early);
    assert_eq!((solver.orders_used(), solver.converged()), (1, false));
    assert!(solver.run(|_, _| {}));
    let stepped_early = solver.solution();
    solver.set_stopping_rule(late.epsilon, late.max_orders, late.extrapolate_tail);
    assert!(solver.run(|_, _| {}));
    let stepped_late = solver.solution();
    assert!(stepped_late.orders_used > stepped_early.orders_used);
    assert!(stepped_early.tail_weights.iter().all(|&w| w > 0.0), "{:?}", stepped_early.tail_weights);
    assert!(stepped_late.tail_weights.iter().all(|&w| w == 0.0));
    for (stepped, settings) in [(stepped_early, early), (stepped_late, late)] {
        let solved = solve(&model, &settings, |_, _| {});
        assert_eq!(stepped.settings, settings);
        assert_eq!(stepped.orders_used, solved.orders_used);
        assert_eq!(stepped.order_fractions, solved.order_fractions);
        assert_eq!(stepped.tail_weights, solved.tail_weights);
        assert_eq!(stepped.multiple_scattering.data, solved.multiple_scattering.data);
        assert_eq!(stepped.incident_light.data, solved.incident_light.data);
        assert_eq!(stepped.indirect_irradiance.data, solved.indirect_irradiance.data);
    }
}

#[test]
fn no_aerosols_means_no_mie_tables() {
    let mut a = Atmosphere::earth();
    a.mie = None;
    let s = solve(&AtmosphereModel::new(&a).unwrap(), &tiny(), |_, _| {});
    assert!(s.single_mie.is_none());
    let n = s.media.len();
    assert!(s.incident_light.data.chunks(2 * n).all(|t| t[n..].iter().all(|&x| x == 0.0)));
}

#[test]
fn radiance_from_space_missing_the_planet_is_zero() {
    let s = solve(&AtmosphereModel::new(&Atmosphere::earth()).unwrap(), &tiny(), |_, _| {});
    let r = s.radii().top_m + 1e7;
    assert_eq!(s.radiance(r, 0.9, 0.5, 0.5), vec![0.0; 3]);
    assert!(s.radiance(r, -1.0, 0.5, -0.5).iter().all(|&l| l > 0.0));
}

#[test]
fn table_radiance_from_space_missing_the_planet_is_zero() {
    let s = solve(&AtmosphereModel::new(&Atmosphere::earth()).unwrap(), &ReferenceSettings::coarse(), |_, _| {});
    assert_eq!(s.radiance_from_tables(s.radii().top_m + 1e7, 0.9, 0.5, 0.5), vec![0.0; 3]);
    assert!(s.radiance_from_tables(s.radii().bottom_m, 1.0, 0.5, 0.5).iter().all(|&l| l > 0.0));
}

#[test]
fn geometric_tail_weights_follow_the_ratio_of_the_last_two_orders() {
    let w = geometric_tail_weights(&[1.0, 0.5, 2.0, 1.0], &[2.0, 0.5, 1.0, 0.0]);
    // q = 1/2: the tail q/(1-q) = 1; q = 1 and q = 2 are clamped to 0.95 (19); no previous: 0.
    assert!((w[0] - 1.0).abs() < 1e-12);
    assert!((w[1] - 19.0).abs() < 1e-9 && (w[2] - 19.0).abs() < 1e-9);
    assert_eq!(w[3], 0.0);
}

#[test]
fn sum_of_products_matches_the_plain_sum_for_any_length() {
    for len in [0, 1, 3, 4, 5, 8, 2047, 2048] {
        let a: Vec<f64> = (0..len).map(|k| 1.0 + (k as f64 * 0.37).sin()).collect();
        let b: Vec<f64> = (0..len).map(|k| 0.5 + (k as f64 * 1.3).cos().abs()).collect();
        let plain: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
        let got = super::sum_of_products(&a, &b);
        assert!((got - plain).abs() <= 1e-13 * plain.abs().max(1.0), "{len}: {got} against {plain}");
    }
}

#[test]
fn a_band_of_suns_gives_the_full_solve_inside_it_for_a_fraction_of_the_work() {
    // A table with 16 sun columns, the band around a sun 30 deg from the zenith: the
    // solution read inside the band is the full solve's (the march of a ray drifts off its
    // column by d / r_bottom, nothing over these short rays at the ground and 1 km up).
    let model = AtmosphereModel::new(&Atmosphere::earth()).unwrap();
    let size = ScatteringTableSize { r: 8, mu: 16, mu_s: 16, nu: 4 };
    let full_settings = ReferenceSettings {
        scattering_size: size,
        multiple_scattering_size: size,
        irradiance_size: IrradianceTableSize { width: 32, height: 8 },
        max_orders: 3,
        epsilon: 0.0,
        ..ReferenceSettings::coarse()
    };
    let band_settings = ReferenceSettings { sun_zenith_band_deg: Some([27.0, 33.0]), ..full_settings };
    let suns = SunTexels::of_settings(&model.radii, model.scattering_axes(), size, &band_settings);
    assert!(suns.count() < size.mu_s / 2, "{suns:?}");
    let full = solve(&model, &full_settings, |_, _| {});
    let band = solve(&model, &band_settings, |_, _| {});
    let mu_s = 30f64.to_radians().cos();
    let r = model.radii.bottom_m;
    let mut largest: f64 = 0.0;
    for (altitude, mu, nu) in
        [(0.0, 1.0, mu_s), (0.0, 0.05, 0.0), (0.0, 0.5, -0.2), (1000.0, -0.4, -0.5), (1000.0, 0.0, 0.8)]
    {
        let (a, b) = (full.radiance(r + altitude, mu, mu_s, nu), band.radiance(r + altitude, mu, mu_s, nu));
        for (x, y) in a.iter().zip(&b) {
            largest = largest.max((y / x - 1.0).abs());
        }
    }
    eprintln!("band {suns:?} of {} columns: largest difference {largest:.1e}", size.mu_s);
    assert!(largest < 1e-4, "{largest}");
    // The ground's indirect irradiance is solved on the irradiance texels either side of the
    // band alone (they integrate the light of the band's edge columns: 1.5e-4 from the full
    // solve, measured); the other texels copy the nearest of them.
    let (first, last) = SunTexels::irradiance_columns(&band_settings);
    let (e_full, e_band) = (&full.indirect_irradiance, &band.indirect_irradiance);
    assert!(last - first + 1 < e_full.width / 2, "{first}..{last}");
    for y in 0..e_full.height {
        for x in 0..e_full.width {
            let c = x.clamp(first, last);
            for k in 0..e_full.channels {
                let (a, b) = (e_full.get(x, y, k), e_band.get(c, y, k));
                if x == c {
                    assert!((b / a - 1.0).abs() < 3e-4, "irradiance texel ({x}, {y}): {b} against {a}");
                } else {
                    assert_eq!(e_band.get(x, y, k), b, "irradiance texel ({x}, {y}) copies ({c}, {y})");
                }
            }
        }
    }
    assert!(band.solves_sun(mu_s) && full.solves_sun(0.2) && !band.solves_sun(0.2));
    // Outside the band the tables hold copies of its edge, not the full solve.
    let far = (full.radiance(r, 1.0, 0.2, 0.2), band.radiance(r, 1.0, 0.2, 0.2));
    eprintln!("outside it: {:+.1}%", 100.0 * (far.1[1] / far.0[1] - 1.0));
    assert!((far.1[1] / far.0[1] - 1.0).abs() > 1e-2, "{far:?}");
}

#[test]
fn cubic_nu_reads_come_nearer_the_solve_on_finer_nu_texels() {
    // The fog's aureole at orders 1..3 on 4 nu texels read linearly and cubically, against
    // 16 nu texels read linearly: the cubic read is nearer in the sum over the views.
    let model = AtmosphereModel::new(&crate::Preset::Fog.atmosphere()).unwrap().at_wavelengths(&[550.0]);
    let size = ScatteringTableSize { r: 8, mu: 16, mu_s: 16, nu: 4 };
    let coarse = small_fog_settings(size, 3);
    let cubic = ReferenceSettings { cubic_nu_reads: true, ..coarse };
    let fine_size = ScatteringTableSize { nu: 16, ..size };
    let fine = ReferenceSettings { scattering_size: fine_size, multiple_scattering_size: fine_size, ..coarse };
    let [a, b, c] = [coarse, cubic, fine].map(|s| solve(&model, &s, |_, _| {}));
    assert!(b.axes.nu_interpolation_cubic && !a.axes.nu_interpolation_cubic);
    let (linear_error, cubic_error) = errors_over_fog_views(&c, [&a, &b], ["linear", "cubic"]);
    assert!(cubic_error < 0.7 * linear_error, "{cubic_error} against {linear_error}");
}

#[test]
fn exponential_steps_come_nearer_a_converged_march_than_the_trapezoid() {
    // The fog at orders 1..3, its multiple scattering marched in steps of up to 0.5 optically
    // (at least 10 a ray) by either rule, against the trapezoid on steps of 0.01: in a fog
    // the trapezoid is bright by the transmittance's curvature (Δτ² / 12 of a step), the
    // exponential rule by the source's alone. Measured (the sum of the differences over the
    // texels of orders 2 and 3 against their sum): steps of 0.1 / 0.2 / 0.5 the trapezoid
    // 0.85 / 2.5 / 10.7%, the exponential rule 0.61 / 1.5 / 5.7% (the source, read from
    // tables of 8 rows here, is far from linear between the nodes).
    let model = AtmosphereModel::new(&crate::Preset::Fog.atmosphere()).unwrap().at_wavelengths(&[550.0]);
    let size = ScatteringTableSize { r: 8, mu: 16, mu_s: 16, nu: 4 };
    let converged = ReferenceSettings {
        multiple_scattering_march: MarchSettings { min_steps: 10, max_step_optical_depth: 0.01 },
        ..small_fog_settings(size, 3)
    };
    let coarse_march = MarchSettings { min_steps: 10, max_step_optical_depth: 0.5 };
    let trapezoid = ReferenceSettings { multiple_scattering_march: coarse_march, ..converged };
    let exponential = ReferenceSettings { multiple_scattering_step_rule: StepRule::Exponential, ..trapezoid };
    let [a, b, c] = [trapezoid, exponential, converged].map(|s| solve(&model, &s, |_, _| {}));
    // Orders 2 and 3 summed, over every texel (single scattering is marched apart), as the
    // sum of the differences against the sum of the converged values.
    let off = |s: &ReferenceSolution| {
        let pairs = s.multiple_scattering.data.iter().zip(&c.multiple_scattering.data);
        pairs.map(|(x, z)| (x - z).abs()).sum::<f64>() / c.multiple_scattering.data.iter().sum::<f64>()
    };
    let (trapezoid_error, exponential_error) = (off(&a), off(&b));
    eprintln!("trapezoid {:.3}%, exponential {:.3}% off", 100.0 * trapezoid_error, 100.0 * exponential_error);
    assert!(exponential_error < 0.65 * trapezoid_error, "{exponential_error} against {trapezoid_error}");
}

#[test]
fn coarse_high_orders_cost_only_their_own_accuracy() {
    // The fog at orders 1..6 on 8 nu texels; orders 4..6 on 4 (`CoarseOrders`), resampled
    // onto the 8 to be summed; every order of 2..6 on 4. The coarse high orders come nearer
    // the fine solve than coarse orders throughout, the sums keep the fine tables' size, and
    // coarse orders of the fine size are the fine solve itself.
    let model = AtmosphereModel::new(&crate::Preset::Fog.atmosphere()).unwrap().at_wavelengths(&[550.0]);
    let size = ScatteringTableSize { r: 8, mu: 16, mu_s: 16, nu: 8 };
    let coarse_size = ScatteringTableSize { nu: 4, ..size };
    let fine = small_fog_settings(size, 6);
    let high = ReferenceSettings { coarse_orders: Some(CoarseOrders { from_order: 4, size: coarse_size }), ..fine };
    let all = ReferenceSettings { multiple_scattering_size: coarse_size, ..fine };
    let same = ReferenceSettings { coarse_orders: Some(CoarseOrders { from_order: 4, size }), ..fine };
    let [a, b, c, d] = [fine, high, all, same].map(|s| solve(&model, &s, |_, _| {}));
    assert_eq!(b.multiple_scattering.size, size);
    assert_eq!(b.incident_light.size, size);
    assert_eq!(d.multiple_scattering.data, a.multiple_scattering.data);
    assert_eq!(d.incident_light.data, a.incident_light.data);
    let (high_error, all_error) = errors_over_fog_views(&a, [&b, &c], ["high orders coarse", "all"]);
    assert!(high_error < 0.5 * all_error, "{high_error} against {all_error}");
}

#[test]
fn resampling_onto_the_same_size_gives_the_band_back() {
    // Every texel of the band but the degenerate rows (ground rays at the ground, sky rays at
    // the top), which are computed and read 1/100 texel inside (`scattering_texel_uvwz`).
    let model = AtmosphereModel::new(&crate::Preset::Fog.atmosphere()).unwrap().at_wavelengths(&[550.0]);
    let settings = ReferenceSettings { sun_zenith_band_deg: Some([27.0, 33.0]), ..tiny() };
    let solution = solve(&model, &settings, |_, _| {});
    let table = &solution.multiple_scattering;
    let suns = SunTexels::of_settings(&model.radii, solution.axes, table.size, &settings);
    let back = resampled_table_for_suns(&model.radii, solution.axes, table, table.size, suns);
    let [w, h, d] = table.size.extent_3d();
    let mut compared = 0;
    for (k, (x, y)) in table.data.iter().zip(&back.data).enumerate() {
        let texel = (k / table.channels) as u32;
        let (column, row, plane) = (texel % w, (texel / w) % h, texel / w / h);
        let degenerate = (row < h / 2 && plane == 0) || (row >= h / 2 && plane == d - 1);
        if suns.contains_texel_column(table.size, column) && !degenerate {
            assert!((x - y).abs() <= 1e-12 * x.abs(), "texel {k}: {x} against {y}");
            compared += 1;
        }
    }
    assert!(compared > table.data.len() / 2, "{compared}");
}
