//! Adaptive triangulation of a height grid by greedy insertion (Garland & Heckbert 1995)
//! over spade's Delaunay triangulation.
//!
//! Start from the four corners. Every triangle keeps its candidate: the sample inside it
//! (edges included) of largest vertical error `|z(i, j) − ẑ(i, j)|`, where `ẑ` interpolates
//! the triangle's vertex values linearly (barycentric weights in grid space). A max-heap
//! holds the candidates; the worst one is inserted, and only the triangles incident to the
//! new vertex are rescanned (Delaunay insertion only creates triangles around the new
//! vertex; older heap entries whose face no longer has the same three vertices are stale
//! and skipped). Insertion stops when the worst candidate is within the requested error or
//! the triangle budget is reached. Points go in in error order, which is effectively random,
//! so spade's hierarchy hint generator locates them (see ../shared/references/terrain.md).
//!
//! Greedy insertion never removes a vertex, but vertices inserted early, while triangles
//! were large, often become redundant once their neighbourhood is refined. A decimation
//! pass then removes each inner vertex in turn and keeps it removed when every triangle of
//! the re-triangulated hole is still within the error; a repair pass of greedy insertion
//! over all triangles follows (spade may break Delaunay ties differently on removal), so the
//! bound holds exactly as before. On a 1025² fractal at 1 m this gives ~10% fewer triangles
//! than plain greedy insertion (the `delatin` crate's algorithm).

use crate::error::TerrainError;
use atmo_core::error::InvalidField;
use spade::handles::{FixedFaceHandle, FixedVertexHandle, InnerTag};
use spade::{DelaunayTriangulation, HasPosition, HierarchyHintGenerator, Point2, Triangulation as _};
use std::collections::BinaryHeap;

/// What ends the insertion. Defaults: 1 m, no triangle budget, one decimation pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TriangulationSettings {
    /// Largest vertical error allowed at any sample, m (>= 0).
    pub max_error_m: f64,
    /// Stop once the mesh has this many triangles (>= 2), even above the error.
    pub max_triangles: Option<usize>,
    /// Decimation passes after the insertion, each followed by a repair insertion (see the
    /// module documentation); 0 gives plain greedy insertion. Ignored with a triangle
    /// budget. Default 1: about 10% fewer triangles for about 3x the time.
    pub decimation_passes: u32,
}

impl Default for TriangulationSettings {
    fn default() -> Self {
        TriangulationSettings { max_error_m: 1.0, max_triangles: None, decimation_passes: 1 }
    }
}

impl TriangulationSettings {
    /// The defaults with a maximum error of `max_error_m` metres.
    pub fn within(max_error_m: f64) -> Self {
        TriangulationSettings { max_error_m, ..Default::default() }
    }

    /// Checks `max_error_m` (finite, >= 0) and `max_triangles` (>= 2).
    pub fn validate(&self) -> Result<(), InvalidField> {
        if !(self.max_error_m >= 0.0 && self.max_error_m.is_finite()) {
            return Err(InvalidField::new("max_error_m", self.max_error_m, "[0, inf) m"));
        }
        if let Some(n) = self.max_triangles
            && n < 2
        {
            return Err(InvalidField::new("max_triangles", n, ">= 2"));
        }
        Ok(())
    }
}

/// An adaptive triangulation of a grid.
#[derive(Debug, Clone, PartialEq)]
pub struct GridTriangulation {
    /// Grid width and height, samples.
    pub width: usize,
    /// Grid rows.
    pub height: usize,
    /// The vertices, as grid coordinates `[column, row]` of samples.
    pub vertices: Vec<[u32; 2]>,
    /// Triangles as indices into `vertices`, counter-clockwise seen from above with rows
    /// running south (so east x north x up is right-handed).
    pub triangles: Vec<[u32; 3]>,
    /// The largest vertical error over every sample of the grid, m, measured on the final
    /// mesh by [`measure_max_error`].
    pub max_error_m: f64,
}

#[derive(Clone, Copy)]
struct GridPoint {
    column: u32,
    row: u32,
}

impl HasPosition for GridPoint {
    type Scalar = f64;
    // Rows run south: y = -row keeps spade's counter-clockwise faces counter-clockwise
    // seen from above.
    fn position(&self) -> Point2<f64> {
        Point2::new(self.column as f64, -(self.row as f64))
    }
}

type Tin = DelaunayTriangulation<GridPoint, (), (), (), HierarchyHintGenerator<f64>>;

/// A triangle's worst sample.
#[derive(Clone, Copy, PartialEq)]
struct Candidate {
    error_m: f64,
    column: u32,
    row: u32,
    face: FixedFaceHandle<InnerTag>,
    vertices: [usize; 3],
}

impl Eq for Candidate {}
impl PartialOrd for Candidate {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Candidate {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.error_m.total_cmp(&other.error_m)
    }
}

/// Visits every grid sample inside the triangle `a, b, c` (grid coordinates, edges and
/// vertices included) with its barycentric weights times twice the signed area: exact
/// integer edge functions, so a sample on a shared edge belongs to both triangles.
#[inline]
fn for_each_sample(a: [i64; 2], b: [i64; 2], c: [i64; 2], mut visit: impl FnMut(i64, i64, [i64; 3], i64)) {
    let orient = |p: [i64; 2], q: [i64; 2], x: i64, y: i64| (q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0]);
    let area = orient(a, b, c[0], c[1]);
    if area == 0 {
        return;
    }
    let s = area.signum();
    let (x0, x1) = (a[0].min(b[0]).min(c[0]), a[0].max(b[0]).max(c[0]));
    let (y0, y1) = (a[1].min(b[1]).min(c[1]), a[1].max(b[1]).max(c[1]));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let w = [orient(b, c, x, y) * s, orient(c, a, x, y) * s, orient(a, b, x, y) * s];
            if w[0] >= 0 && w[1] >= 0 && w[2] >= 0 {
                visit(x, y, w, area * s);
            }
        }
    }
}

/// The worst sample of the triangle with grid-coordinate vertices `v` (values `z`).
fn worst_sample(width: usize, values: &[f64], v: [[i64; 2]; 3]) -> (f64, u32, u32) {
    let z = |p: [i64; 2]| values[p[1] as usize * width + p[0] as usize];
    let (za, zb, zc) = (z(v[0]), z(v[1]), z(v[2]));
    let mut best = (-1.0, 0, 0);
    for_each_sample(v[0], v[1], v[2], |x, y, w, area| {
        let interpolated = (w[0] as f64 * za + w[1] as f64 * zb + w[2] as f64 * zc) / area as f64;
        let e = (values[y as usize * width + x as usize] - interpolated).abs();
        if e > best.0 {
            best = (e, x as u32, y as u32);
        }
    });
    best
}

fn face_vertices(tin: &Tin, face: FixedFaceHandle<InnerTag>) -> ([usize; 3], [[i64; 2]; 3]) {
    let f = tin.face(face);
    let vs = f.vertices();
    let ids = vs.map(|v| v.fix().index());
    let coords = vs.map(|v| {
        let d = v.data();
        [d.column as i64, d.row as i64]
    });
    (ids, coords)
}

fn candidate(tin: &Tin, width: usize, values: &[f64], face: FixedFaceHandle<InnerTag>) -> Candidate {
    let (vertices, coords) = face_vertices(tin, face);
    let (error_m, column, row) = worst_sample(width, values, coords);
    Candidate { error_m, column, row, face, vertices }
}

/// Inserts worst samples until every triangle is within `max_error` or the mesh has
/// `budget` triangles. Starts from every face of `tin`.
fn greedy_insertion(
    tin: &mut Tin,
    width: usize,
    values: &[f64],
    max_error: f64,
    budget: usize,
) -> Result<(), TerrainError> {
    let insert_error =
        |e: spade::InsertionError| TerrainError::format("<grid>", format!("triangulation failed: {e:?}"));
    let mut heap = BinaryHeap::new();
    for face in tin.fixed_inner_faces() {
        let c = candidate(tin, width, values, face);
        if c.error_m > max_error {
            heap.push(c);
        }
    }
    while let Some(c) = heap.pop() {
        if tin.num_inner_faces() >= budget {
            break;
        }
        if c.face.index() >= tin.num_all_faces() || face_vertices(tin, c.face).0 != c.vertices {
            continue; // stale: the face was split or flipped since
        }
        let hint = FixedVertexHandle::from_index(c.vertices[0]);
        let v = tin.insert_with_hint(GridPoint { column: c.column, row: c.row }, hint).map_err(insert_error)?;
        let around: Vec<FixedFaceHandle<InnerTag>> =
            tin.vertex(v).out_edges().filter_map(|e| e.face().as_inner().map(|f| f.fix())).collect();
        for face in around {
            let c = candidate(tin, width, values, face);
            if c.error_m > max_error {
                heap.push(c);
            }
        }
    }
    Ok(())
}

/// Triangulates a `width` x `height` grid of values (m, row-major) until every sample is
/// within `settings.max_error_m` of the mesh, or the triangle budget is reached.
pub fn triangulate(
    width: usize,
    height: usize,
    values: &[f64],
    settings: &TriangulationSettings,
) -> Result<GridTriangulation, TerrainError> {
    settings.validate()?;
    if width < 2 || height < 2 || values.len() != width * height {
        return Err(TerrainError::format(
            "<grid>",
            format!("{} values for a {width} x {height} grid (at least 2 x 2)", values.len()),
        ));
    }
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(TerrainError::format("<grid>", format!("value {k} is {} (must be finite)", values[k])));
    }
    let mut tin = Tin::new();
    let (w, h) = (width as u32 - 1, height as u32 - 1);
    let insert_error =
        |e: spade::InsertionError| TerrainError::format("<grid>", format!("triangulation failed: {e:?}"));
    for (column, row) in [(0, 0), (w, 0), (w, h), (0, h)] {
        tin.insert(GridPoint { column, row }).map_err(insert_error)?;
    }
    let budget = settings.max_triangles.unwrap_or(usize::MAX);
    greedy_insertion(&mut tin, width, values, settings.max_error_m, budget)?;
    if settings.max_triangles.is_none() {
        for _ in 0..settings.decimation_passes {
            decimate(&mut tin, width, values, settings.max_error_m);
            greedy_insertion(&mut tin, width, values, settings.max_error_m, budget)?;
        }
    }
    let vertices: Vec<[u32; 2]> = tin.vertices().map(|v| [v.data().column, v.data().row]).collect();
    let triangles: Vec<[u32; 3]> = tin.inner_faces().map(|f| f.vertices().map(|v| v.fix().index() as u32)).collect();
    let mut t = GridTriangulation { width, height, vertices, triangles, max_error_m: 0.0 };
    t.max_error_m = measure_max_error(&t, values)?;
    Ok(t)
}

fn faces_within(tin: &Tin, width: usize, values: &[f64], v: FixedVertexHandle, max_error: f64) -> bool {
    tin.vertex(v).out_edges().filter_map(|e| e.face().as_inner().map(|f| f.fix())).all(|f| {
        let (_, coords) = face_vertices(tin, f);
        worst_sample(width, values, coords).0 <= max_error
    })
}

/// One decimation pass: every vertex inside the grid, in insertion order, is removed and
/// put back unless every triangle of the re-triangulated hole (the triangles around its
/// former neighbours) stays within `max_error`. Returns how many were removed.
fn decimate(tin: &mut Tin, width: usize, values: &[f64], max_error: f64) -> usize {
    let points: Vec<GridPoint> = tin.vertices().map(|v| *v.data()).collect();
    let (w, h) = (width as u32 - 1, (values.len() / width) as u32 - 1);
    let mut removed = 0;
    for p in points {
        if p.column == 0 || p.row == 0 || p.column == w || p.row == h {
            continue;
        }
        let Some(v) = tin.locate_vertex(p.position()) else { continue };
        let v = v.fix();
        let ring: Vec<Point2<f64>> = tin.vertex(v).out_edges().map(|e| e.to().position()).collect();
        tin.remove(v);
        let within = ring
            .iter()
            .all(|q| tin.locate_vertex(*q).is_some_and(|n| faces_within(tin, width, values, n.fix(), max_error)));
        if within {
            removed += 1;
        } else {
            // Re-inserting a grid point inside the hull cannot fail; if it did, the repair
            // pass that follows would restore the error bound anyway.
            let _ = tin.insert(p);
        }
    }
    removed
}

/// The largest vertical error of the mesh over every sample of the grid, m. Each sample
/// is interpolated in every triangle that covers it; a sample covered by none is an error
/// (the mesh has a hole).
pub fn measure_max_error(t: &GridTriangulation, values: &[f64]) -> Result<f64, TerrainError> {
    let mut covered = vec![false; t.width * t.height];
    let mut max_error: f64 = 0.0;
    for tri in &t.triangles {
        let v = tri.map(|k| {
            let p = t.vertices[k as usize];
            [p[0] as i64, p[1] as i64]
        });
        let z = v.map(|p| values[p[1] as usize * t.width + p[0] as usize]);
        for_each_sample(v[0], v[1], v[2], |x, y, w, area| {
            let k = y as usize * t.width + x as usize;
            let interpolated = (w[0] as f64 * z[0] + w[1] as f64 * z[1] + w[2] as f64 * z[2]) / area as f64;
            max_error = max_error.max((values[k] - interpolated).abs());
            covered[k] = true;
        });
    }
    if let Some(k) = covered.iter().position(|c| !c) {
        return Err(TerrainError::format(
            "<mesh>",
            format!("sample {} {} is covered by no triangle", k % t.width, k / t.width),
        ));
    }
    Ok(max_error)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::fractal_heights;

    fn f64s(v: &[f32]) -> Vec<f64> {
        v.iter().map(|&x| x as f64).collect()
    }

    #[test]
    fn a_plane_needs_two_triangles() {
        let values: Vec<f64> = (0..33 * 17).map(|k| 2.0 * (k % 33) as f64 - 0.5 * (k / 33) as f64).collect();
        let t = triangulate(33, 17, &values, &TriangulationSettings::within(1e-9)).unwrap();
        assert_eq!(t.triangles.len(), 2);
        assert!(t.max_error_m < 1e-9);
    }

    #[test]
    fn error_bound_holds_and_zero_error_reproduces_the_grid() {
        let values = f64s(&fractal_heights(65, 49, 300.0, 16.0, 6, 11));
        for e in [0.0, 0.5, 2.0, 10.0] {
            let t = triangulate(65, 49, &values, &TriangulationSettings::within(e)).unwrap();
            assert!(t.max_error_m <= e, "measured {} > {e}", t.max_error_m);
            if e == 0.0 {
                // Every sample must become a vertex (the relief has no exactly planar region).
                assert!(t.vertices.len() > 65 * 49 * 9 / 10);
            }
        }
    }

    #[test]
    fn triangle_budget_is_respected() {
        let values = f64s(&fractal_heights(65, 65, 300.0, 16.0, 6, 3));
        let t = triangulate(
            65,
            65,
            &values,
            &TriangulationSettings { max_error_m: 0.0, max_triangles: Some(200), ..Default::default() },
        )
        .unwrap();
        assert!(t.triangles.len() <= 202 && t.triangles.len() >= 190, "{}", t.triangles.len());
        assert!(t.max_error_m > 0.0);
    }

    #[test]
    fn triangles_are_counter_clockwise_from_above() {
        let values = f64s(&fractal_heights(17, 17, 50.0, 8.0, 4, 5));
        let t = triangulate(17, 17, &values, &TriangulationSettings::default()).unwrap();
        for tri in &t.triangles {
            let [a, b, c] = tri.map(|k| t.vertices[k as usize].map(|x| x as f64));
            // East = column, north = -row.
            let cross = (b[0] - a[0]) * (-(c[1] - a[1])) - (-(b[1] - a[1])) * (c[0] - a[0]);
            assert!(cross > 0.0);
        }
    }

    #[test]
    fn bad_settings_are_refused() {
        let v = vec![0.0; 4];
        for s in [
            TriangulationSettings::within(-1.0),
            TriangulationSettings::within(f64::NAN),
            TriangulationSettings { max_error_m: 1.0, max_triangles: Some(1), ..Default::default() },
        ] {
            assert!(triangulate(2, 2, &v, &s).is_err());
        }
        assert!(triangulate(2, 2, &[0.0, f64::NAN, 0.0, 0.0], &TriangulationSettings::default()).is_err());
        assert!(triangulate(3, 2, &v, &TriangulationSettings::default()).is_err());
    }
}
