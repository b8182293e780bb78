//! Triangle meshes: the terrain's adaptive mesh in its tile frame, and obstacle meshes
//! (any triangles in their own space, placed by a transform).

use crate::error::TerrainError;
use crate::heightmap::{Heightmap, TileFrame};
use crate::surface::Surface;
use crate::triangulate::{GridTriangulation, TriangulationSettings, triangulate};
use glam::{Vec2, Vec3};
use std::io::Write;
use std::path::Path;
use std::time::{Duration, Instant};

/// The unit normal at sample `(i, j)` of a grid of local positions (`width` x `height`,
/// row-major, rows running south): `normalize(∂p/∂east × ∂p/∂north)` from central
/// differences (one-sided on the edges).
pub fn grid_normal(local: &[Vec3], width: usize, height: usize, i: usize, j: usize) -> Vec3 {
    let at = |i: usize, j: usize| local[j * width + i];
    let east = at((i + 1).min(width - 1), j) - at(i.saturating_sub(1), j);
    let north = at(i, j.saturating_sub(1)) - at(i, (j + 1).min(height - 1));
    east.cross(north).normalize()
}

/// An indexed triangle mesh in its own space (an obstacle: a building, a tower, a model).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions, m.
    pub positions: Vec<Vec3>,
    /// Triangles, as indices into `positions`.
    pub indices: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// Checks that every position is finite and every index in range; `name` names the
    /// mesh (its file) in the error.
    pub fn validate(&self, name: &str) -> Result<(), TerrainError> {
        if let Some(k) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(TerrainError::format(
                name,
                format!("vertex {k} is {:?} (positions must be finite)", self.positions[k]),
            ));
        }
        let n = self.positions.len();
        if let Some(k) = self.indices.iter().position(|t| t.iter().any(|&i| i as usize >= n)) {
            return Err(TerrainError::format(
                name,
                format!("triangle {k} indexes {:?}, but the mesh has {n} vertices", self.indices[k]),
            ));
        }
        Ok(())
    }

    /// An axis-aligned box centred on the origin with the given half extents, m (12
    /// triangles, outward counter-clockwise).
    pub fn cuboid(half_extents: Vec3) -> Self {
        let h = half_extents;
        let positions = (0..8)
            .map(|k| {
                Vec3::new(
                    if k & 1 == 0 { -h.x } else { h.x },
                    if k & 2 == 0 { -h.y } else { h.y },
                    if k & 4 == 0 { -h.z } else { h.z },
                )
            })
            .collect();
        let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
        let indices = quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect();
        TriangleMesh { positions, indices }
    }

    /// The corners of one triangle.
    pub fn triangle(&self, k: usize) -> [Vec3; 3] {
        self.indices[k].map(|i| self.positions[i as usize])
    }
}

/// The terrain's adaptive mesh, in the tile frame (f32 metres east, north, up from the
/// tile origin), with per-vertex normals, texture coordinates and surfaces.
#[derive(Debug, Clone, PartialEq)]
pub struct TerrainMesh {
    /// The frame the positions are relative to.
    pub frame: TileFrame,
    /// Vertex positions, m, on the curved ground (the tile's edges lie below its origin's
    /// tangent plane).
    pub positions_m: Vec<Vec3>,
    /// Unit normals from the heightmap's central differences.
    pub normals: Vec<Vec3>,
    /// Texture coordinates: (column, row) / (width - 1, height - 1).
    pub uvs: Vec<Vec2>,
    /// Surface of each vertex (from [`crate::surface`]), when given.
    pub surfaces: Option<Vec<Surface>>,
    /// Triangles, counter-clockwise seen from above.
    pub indices: Vec<[u32; 3]>,
    /// The grid sample of each vertex, `[column, row]`.
    pub grid_vertices: Vec<[u32; 2]>,
    /// The largest vertical error over every heightmap sample, m (tile frame's up axis,
    /// curvature included).
    pub max_error_m: f64,
    /// Time spent triangulating.
    pub triangulation_time: Duration,
}

impl TerrainMesh {
    /// Places `map` on a sphere of `planet_radius_m`, triangulates the heights in the tile
    /// frame (so the error bound includes the curvature of the ground) and gathers the
    /// vertices. `surfaces`, one per sample, are carried to the vertices.
    pub fn build(
        map: &Heightmap,
        settings: &TriangulationSettings,
        planet_radius_m: f64,
        surfaces: Option<&[Surface]>,
    ) -> Result<Self, TerrainError> {
        if let Some(s) = surfaces
            && s.len() != map.heights_m.len()
        {
            return Err(TerrainError::format(
                "<surfaces>",
                format!("{} surfaces for {} samples", s.len(), map.heights_m.len()),
            ));
        }
        let frame = map.tile_frame(planet_radius_m);
        let local = map.local_positions(&frame);
        let values: Vec<f64> = local.iter().map(|p| p.z as f64).collect();
        let start = Instant::now();
        let grid = triangulate(map.width, map.height, &values, settings)?;
        let triangulation_time = start.elapsed();
        Ok(Self::from_grid(map, frame, &local, &grid, surfaces, triangulation_time))
    }

    fn from_grid(
        map: &Heightmap,
        frame: TileFrame,
        local: &[Vec3],
        grid: &GridTriangulation,
        surfaces: Option<&[Surface]>,
        triangulation_time: Duration,
    ) -> Self {
        let (w, h) = (map.width, map.height);
        let at = |i: usize, j: usize| local[j * w + i];
        let mut positions_m = Vec::with_capacity(grid.vertices.len());
        let mut normals = Vec::with_capacity(grid.vertices.len());
        let mut uvs = Vec::with_capacity(grid.vertices.len());
        for &[c, r] in &grid.vertices {
            let (i, j) = (c as usize, r as usize);
            positions_m.push(at(i, j));
            normals.push(grid_normal(local, w, h, i, j));
            uvs.push(Vec2::new(c as f32 / (w - 1) as f32, r as f32 / (h - 1) as f32));
        }
        let surfaces = surfaces.map(|s| grid.vertices.iter().map(|&[c, r]| s[r as usize * w + c as usize]).collect());
        TerrainMesh {
            frame,
            positions_m,
            normals,
            uvs,
            surfaces,
            indices: grid.triangles.clone(),
            grid_vertices: grid.vertices.clone(),
            max_error_m: grid.max_error_m,
            triangulation_time,
        }
    }

    /// The mesh's triangles as a [`TriangleMesh`] (positions and indices only).
    pub fn triangle_mesh(&self) -> TriangleMesh {
        TriangleMesh { positions: self.positions_m.clone(), indices: self.indices.clone() }
    }

    /// Writes the mesh as Wavefront OBJ (positions, texture coordinates, normals; one
    /// `usemtl`-free group), readable by tobj and any modeller.
    pub fn write_obj(&self, path: &Path) -> Result<(), TerrainError> {
        let name = path.display().to_string();
        let io = |e: std::io::Error| TerrainError::Io { path: name.clone(), reason: e.to_string() };
        let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(io)?);
        writeln!(
            out,
            "# atmo terrain: {} vertices, {} triangles, max error {:.3} m; tile origin lat {:.8} lon {:.8}, axes east north up (m)",
            self.positions_m.len(),
            self.indices.len(),
            self.max_error_m,
            self.frame.place.latitude_deg,
            self.frame.place.longitude_deg
        )
        .map_err(io)?;
        for p in &self.positions_m {
            writeln!(out, "v {} {} {}", p.x, p.y, p.z).map_err(io)?;
        }
        for t in &self.uvs {
            writeln!(out, "vt {} {}", t.x, 1.0 - t.y).map_err(io)?;
        }
        for n in &self.normals {
            writeln!(out, "vn {} {} {}", n.x, n.y, n.z).map_err(io)?;
        }
        for t in &self.indices {
            let [a, b, c] = t.map(|i| i + 1);
            writeln!(out, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}").map_err(io)?;
        }
        out.flush().map_err(io)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{fractal, ridge};
    use crate::heightmap::EARTH_RADIUS_M;

    #[test]
    fn cuboid_is_closed_and_outward() {
        let m = TriangleMesh::cuboid(Vec3::new(1.0, 2.0, 3.0));
        assert_eq!(m.indices.len(), 12);
        m.validate("box").unwrap();
        for k in 0..12 {
            let [a, b, c] = m.triangle(k);
            let n = (b - a).cross(c - a);
            assert!(n.dot((a + b + c) / 3.0) > 0.0, "triangle {k} faces inwards");
        }
        let bad = TriangleMesh { positions: vec![Vec3::ZERO], indices: vec![[0, 0, 1]] };
        assert!(bad.validate("bad").unwrap_err().to_string().contains("triangle 0"));
    }

    #[test]
    fn terrain_mesh_has_upward_normals_and_bounded_error() {
        let map = fractal(65, 65, 30.0, 400.0, 2);
        let m = TerrainMesh::build(&map, &TriangulationSettings::within(2.0), EARTH_RADIUS_M, None).unwrap();
        assert!(m.max_error_m <= 2.0);
        for (t, n) in m.indices.iter().zip(0..) {
            let [a, b, c] = t.map(|i| m.positions_m[i as usize]);
            assert!((b - a).cross(c - a).z > 0.0, "triangle {n} faces down");
        }
        assert!(m.normals.iter().all(|n| n.z > 0.0 && (n.length() - 1.0).abs() < 1e-5));
    }

    #[test]
    fn a_flat_ground_still_curves_with_the_planet() {
        // 20 km of flat ground: the corners are r²/2R ≈ 63 m below the centre's tangent
        // plane, so a 1 m error needs more than two triangles.
        let map = ridge(201, 201, 100.0, 0, 0.0, 1.0);
        let m = TerrainMesh::build(&map, &TriangulationSettings::default(), EARTH_RADIUS_M, None).unwrap();
        assert!(m.indices.len() > 2 && m.max_error_m <= 1.0);
        let corner = m.positions_m[m.grid_vertices.iter().position(|v| *v == [0, 0]).unwrap()];
        assert!((corner.z + (corner.x.powi(2) + corner.y.powi(2)) / (2.0 * EARTH_RADIUS_M as f32)).abs() < 0.1);
    }

    #[test]
    fn obj_output_is_readable() {
        let map = fractal(9, 9, 10.0, 20.0, 1);
        let m = TerrainMesh::build(&map, &TriangulationSettings::default(), EARTH_RADIUS_M, None).unwrap();
        let path = std::env::temp_dir().join(format!("atmo-mesh-{}.obj", std::process::id()));
        m.write_obj(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.lines().filter(|l| l.starts_with("v ")).count(), m.positions_m.len());
        assert_eq!(text.lines().filter(|l| l.starts_with("f ")).count(), m.indices.len());
        std::fs::remove_file(path).ok();
    }
}
