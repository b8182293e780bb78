//! Exact ray tests in f64: the watertight ray/triangle test of Woop, Benthin & Wald (2013)
//! and the slab test for boxes. The BVH uses them for every candidate triangle, and the
//! brute-force reference loops use the same functions, so both answer identically.

use glam::DVec3;

/// A ray `origin + t direction` over `t_min_m < t < t_max_m` (metres when `direction` is a
/// unit vector).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    /// Start, m, in the scene frame.
    pub origin_m: DVec3,
    /// Direction (need not be unit; `t` is in its units).
    pub direction: DVec3,
    /// Hits at `t <= t_min_m` are ignored (0 by default).
    pub t_min_m: f64,
    /// Hits at `t >= t_max_m` are ignored.
    pub t_max_m: f64,
}

impl Ray {
    /// A ray from `origin_m` along `direction` up to `t_max_m`, with `t_min_m = 0`.
    pub fn new(origin_m: DVec3, direction: DVec3, t_max_m: f64) -> Self {
        Ray { origin_m, direction, t_min_m: 0.0, t_max_m }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f64) -> DVec3 {
        self.origin_m + t * self.direction
    }
}

/// A ray prepared for the watertight test: the axis of the direction's largest component
/// becomes `z`, and the shear `(sx, sy, sz)` maps the direction to `(0, 0, 1)`.
#[derive(Debug, Clone, Copy)]
pub struct ShearedRay {
    origin: DVec3,
    kx: usize,
    ky: usize,
    kz: usize,
    sx: f64,
    sy: f64,
    sz: f64,
    t_min: f64,
    t_max: f64,
}

impl ShearedRay {
    /// Prepares `ray` (its direction must not be zero).
    pub fn new(ray: &Ray) -> Self {
        let d = ray.direction;
        let a = d.abs();
        let kz = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let (mut kx, mut ky) = ((kz + 1) % 3, (kz + 2) % 3);
        // Keep the winding: a negative z component mirrors the frame.
        if d[kz] < 0.0 {
            std::mem::swap(&mut kx, &mut ky);
        }
        ShearedRay {
            origin: ray.origin_m,
            kx,
            ky,
            kz,
            sx: d[kx] / d[kz],
            sy: d[ky] / d[kz],
            sz: 1.0 / d[kz],
            t_min: ray.t_min_m,
            t_max: ray.t_max_m,
        }
    }

    /// The hit parameter on triangle `a, b, c` (either side), when
    /// `t_min < t < t_max`. The edge functions `U, V, W` of the sheared corners are
    /// computed from each edge's two corners only, so a ray through a shared edge or vertex
    /// hits at least one of the triangles that share it (no leaks).
    #[inline]
    pub fn intersect(&self, a: DVec3, b: DVec3, c: DVec3) -> Option<f64> {
        let (kx, ky, kz) = (self.kx, self.ky, self.kz);
        let (a, b, c) = (a - self.origin, b - self.origin, c - self.origin);
        let ax = a[kx] - self.sx * a[kz];
        let ay = a[ky] - self.sy * a[kz];
        let bx = b[kx] - self.sx * b[kz];
        let by = b[ky] - self.sy * b[kz];
        let cx = c[kx] - self.sx * c[kz];
        let cy = c[ky] - self.sy * c[kz];
        let u = cx * by - cy * bx;
        let v = ax * cy - ay * cx;
        let w = bx * ay - by * ax;
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t = (u * self.sz * a[kz] + v * self.sz * b[kz] + w * self.sz * c[kz]) / det;
        (t > self.t_min && t < self.t_max).then_some(t)
    }
}

/// The entry and exit parameters of `ray` through the box `[min, max]` (slab test), when
/// the ray meets it within its range.
pub fn ray_box(ray: &Ray, min: DVec3, max: DVec3) -> Option<(f64, f64)> {
    let (mut t0, mut t1) = (ray.t_min_m, ray.t_max_m);
    for k in 0..3 {
        let (o, d) = (ray.origin_m[k], ray.direction[k]);
        if d == 0.0 {
            if o < min[k] || o > max[k] {
                return None;
            }
            continue;
        }
        let (a, b) = ((min[k] - o) / d, (max[k] - o) / d);
        let (near, far) = if a < b { (a, b) } else { (b, a) };
        t0 = t0.max(near);
        t1 = t1.min(far);
        if t0 > t1 {
            return None;
        }
    }
    Some((t0, t1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tri() -> [DVec3; 3] {
        [DVec3::new(0.0, 0.0, 0.0), DVec3::new(1.0, 0.0, 0.0), DVec3::new(0.0, 1.0, 0.0)]
    }

    #[test]
    fn hits_inside_misses_outside_both_sides() {
        let [a, b, c] = tri();
        let down = ShearedRay::new(&Ray::new(DVec3::new(0.25, 0.25, 2.0), DVec3::NEG_Z, 10.0));
        assert!((down.intersect(a, b, c).unwrap() - 2.0).abs() < 1e-12);
        let up = ShearedRay::new(&Ray::new(DVec3::new(0.25, 0.25, -3.0), DVec3::Z, 10.0));
        assert!((up.intersect(a, b, c).unwrap() - 3.0).abs() < 1e-12);
        let miss = ShearedRay::new(&Ray::new(DVec3::new(0.75, 0.75, 2.0), DVec3::NEG_Z, 10.0));
        assert!(miss.intersect(a, b, c).is_none());
        let short = ShearedRay::new(&Ray::new(DVec3::new(0.25, 0.25, 2.0), DVec3::NEG_Z, 1.9));
        assert!(short.intersect(a, b, c).is_none());
    }

    #[test]
    fn shared_edges_and_vertices_do_not_leak() {
        // A fan of triangles around the origin; rays through the shared vertex and edges.
        let ring: Vec<DVec3> = (0..7)
            .map(|k| (k as f64 * std::f64::consts::TAU / 7.0).sin_cos())
            .map(|(s, c)| DVec3::new(c, s, 0.1 * s))
            .collect();
        let centre = DVec3::new(0.0, 0.0, 0.0);
        let tris: Vec<[DVec3; 3]> = (0..7).map(|k| [centre, ring[k], ring[(k + 1) % 7]]).collect();
        let mut targets = vec![centre];
        for corner in &ring {
            for f in [0.1, 0.37, 0.5, 0.93] {
                targets.push(centre.lerp(*corner, f));
            }
        }
        for target in targets {
            for origin in [DVec3::new(0.3, -0.7, 5.0), DVec3::new(-2.0, 1.3, -4.0), DVec3::new(0.01, 0.02, 0.9)] {
                let r = ShearedRay::new(&Ray::new(origin, target - origin, 2.0));
                assert!(
                    tris.iter().any(|t| r.intersect(t[0], t[1], t[2]).is_some()),
                    "leak at {target:?} from {origin:?}"
                );
            }
        }
    }

    #[test]
    fn slab_test() {
        let r = Ray::new(DVec3::new(-1.0, 0.5, 0.5), DVec3::X, 10.0);
        let (a, b) = ray_box(&r, DVec3::ZERO, DVec3::ONE).unwrap();
        assert!((a - 1.0).abs() < 1e-12 && (b - 2.0).abs() < 1e-12);
        assert!(ray_box(&Ray::new(DVec3::new(-1.0, 2.0, 0.5), DVec3::X, 10.0), DVec3::ZERO, DVec3::ONE).is_none());
        assert!(ray_box(&Ray::new(DVec3::new(-1.0, 0.5, 0.5), DVec3::X, 0.5), DVec3::ZERO, DVec3::ONE).is_none());
    }
}
