//! Point clouds from depth images (thesis Sec. 6.2, Alg. 6 step 1) and PLY I/O.
//!
//! Conventions (ROS `sensor_msgs/CameraInfo`, OpenCV): the optical frame has x
//! right, y down, z forward; pixel `(u, v)` (column, row) has its centre at
//! integer coordinates, so depth `z` (metres along the optical axis) at pixel
//! `(u, v)` back-projects to `X = (u − cx)·z/fx, Y = (v − cy)·z/fy, Z = z`.
//! The *table frame* is the rig's world frame: z up, the table top z = 0.

use std::io::{BufRead, BufReader, Read, Write};
use std::path::Path;

use crate::error::{PerceptionError, Result};

/// Pinhole intrinsics in pixels (as a camera driver reports them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    /// Image width (pixels).
    pub width: u32,
    /// Image height (pixels).
    pub height: u32,
    /// Focal length along x (pixels).
    pub fx: f32,
    /// Focal length along y (pixels).
    pub fy: f32,
    /// Principal point x (pixels).
    pub cx: f32,
    /// Principal point y (pixels).
    pub cy: f32,
}

impl Intrinsics {
    /// Checks that the focal lengths are finite and positive.
    pub fn validate(&self) -> Result<()> {
        let ok =
            [self.fx, self.fy].iter().all(|f| f.is_finite() && *f > 0.0) && self.cx.is_finite() && self.cy.is_finite();
        if ok {
            Ok(())
        } else {
            Err(PerceptionError::InvalidInput(format!(
                "intrinsics must have finite positive focal lengths: {self:?}"
            )))
        }
    }

    /// Projects a point in the optical frame to `(u, v)`; `None` behind the camera.
    pub fn project(&self, p: [f32; 3]) -> Option<(f32, f32)> {
        (p[2] > 1e-9).then(|| (self.fx * p[0] / p[2] + self.cx, self.fy * p[1] / p[2] + self.cy))
    }
}

/// A rigid transform as a row-major 4×4 homogeneous matrix (the camera
/// extrinsics `camera_to_world` of the trial folder's `cameras/<cam>.json`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rigid(pub [[f32; 4]; 4]);

impl Rigid {
    /// The identity.
    pub const IDENTITY: Rigid = Rigid([
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]);

    /// Applies the transform to a point.
    pub fn apply(&self, p: [f32; 3]) -> [f32; 3] {
        let m = &self.0;
        let mut q = [0.0f32; 3];
        for (r, out) in q.iter_mut().enumerate() {
            *out = m[r][0] * p[0] + m[r][1] * p[1] + m[r][2] * p[2] + m[r][3];
        }
        q
    }

    /// The inverse, assuming the upper-left 3×3 block is a rotation.
    pub fn inverse(&self) -> Rigid {
        let m = &self.0;
        let mut inv = Rigid::IDENTITY.0;
        for r in 0..3 {
            for c in 0..3 {
                inv[r][c] = m[c][r];
            }
        }
        for row in inv.iter_mut().take(3) {
            row[3] = -(row[0] * m[0][3] + row[1] * m[1][3] + row[2] * m[2][3]);
        }
        Rigid(inv)
    }
}

/// A depth image in metres along the optical axis; `0` or non-finite = no measurement.
#[derive(Clone, Debug, PartialEq)]
pub struct DepthImage {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// Row-major depths (m), `width·height` values.
    pub data: Vec<f32>,
}

impl DepthImage {
    /// Wraps row-major depths; fails if the length is not `width·height`.
    pub fn new(width: u32, height: u32, data: Vec<f32>) -> Result<Self> {
        if data.len() != width as usize * height as usize {
            return Err(PerceptionError::InvalidInput(format!(
                "depth image {width}×{height} needs {} values, got {}",
                width as usize * height as usize,
                data.len()
            )));
        }
        Ok(DepthImage { width, height, data })
    }

    /// From 16-bit millimetres (ROS `16UC1`, 0 = missing), as in `<cam>_depth.png`.
    pub fn from_millimetres(width: u32, height: u32, mm: &[u16]) -> Result<Self> {
        Self::new(width, height, mm.iter().map(|&d| d as f32 / 1000.0).collect())
    }
}

impl DepthImage {
    /// Background subtraction on depth: a copy of `self` in which the pixels
    /// whose depth is within `tolerance` (m) of the `background` depth (the
    /// empty table with the arm at the push start, recorded once by the rig)
    /// are set missing (NaN). Pixels missing in the background are kept.
    /// Removes static clutter such as the arm before clustering (Alg. 6).
    pub fn subtract_background(&self, background: &DepthImage, tolerance: f32) -> Result<DepthImage> {
        if background.width != self.width
            || background.height != self.height
            || background.data.len() != self.data.len()
        {
            return Err(PerceptionError::InvalidInput(format!(
                "background depth is {}×{}, frame is {}×{}",
                background.width, background.height, self.width, self.height
            )));
        }
        if !(tolerance.is_finite() && tolerance >= 0.0) {
            return Err(PerceptionError::InvalidInput(format!(
                "background tolerance must be ≥ 0, got {tolerance}"
            )));
        }
        let data = self
            .data
            .iter()
            .zip(&background.data)
            .map(|(&z, &b)| {
                let valid_b = b.is_finite() && b > 0.0;
                if valid_b && (z - b).abs() <= tolerance {
                    f32::NAN
                } else {
                    z
                }
            })
            .collect();
        Ok(DepthImage {
            width: self.width,
            height: self.height,
            data,
        })
    }
}

/// A point cloud, optionally with colours and the source pixel of each point.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PointCloud {
    /// Points (m).
    pub points: Vec<[f32; 3]>,
    /// Per-point RGB, empty or the same length as `points`.
    pub colours: Vec<[u8; 3]>,
    /// Per-point source pixel `(u, v)`, empty or the same length as `points`
    /// (kept so segmented points can be projected back into the image, Alg. 6).
    pub pixels: Vec<[u32; 2]>,
}

impl PointCloud {
    /// A cloud of bare points.
    pub fn from_points(points: Vec<[f32; 3]>) -> Self {
        PointCloud {
            points,
            ..Default::default()
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether the cloud has no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The sub-cloud of the given indices (colours and pixels follow). The
    /// indices come from this crate's selectors; one out of range panics.
    pub fn select(&self, idx: &[usize]) -> PointCloud {
        PointCloud {
            points: idx.iter().map(|&i| self.points[i]).collect(),
            colours: if self.colours.len() == self.len() {
                idx.iter().map(|&i| self.colours[i]).collect()
            } else {
                vec![]
            },
            pixels: if self.pixels.len() == self.len() {
                idx.iter().map(|&i| self.pixels[i]).collect()
            } else {
                vec![]
            },
        }
    }

    /// Applies a rigid transform to every point.
    pub fn transform(&mut self, t: &Rigid) {
        for p in &mut self.points {
            *p = t.apply(*p);
        }
    }

    /// Centroid; `None` for an empty cloud.
    pub fn centroid(&self) -> Option<[f32; 3]> {
        centroid(&self.points)
    }
}

/// Mean of points (accumulated in f64); `None` if empty.
pub fn centroid(points: &[[f32; 3]]) -> Option<[f32; 3]> {
    if points.is_empty() {
        return None;
    }
    let mut s = [0.0f64; 3];
    for p in points {
        for k in 0..3 {
            s[k] += p[k] as f64;
        }
    }
    let n = points.len() as f64;
    Some([(s[0] / n) as f32, (s[1] / n) as f32, (s[2] / n) as f32])
}

/// Back-projects the valid pixels of a depth image into the camera's optical
/// frame. `colour`, if given, is row-major RGB of the same size (registered).
pub fn depth_to_cloud(depth: &DepthImage, k: &Intrinsics, colour: Option<&[u8]>) -> Result<PointCloud> {
    k.validate()?;
    if depth.width != k.width || depth.height != k.height {
        return Err(PerceptionError::InvalidInput(format!(
            "depth image is {}×{} but the intrinsics are for {}×{}",
            depth.width, depth.height, k.width, k.height
        )));
    }
    if depth.data.len() != depth.width as usize * depth.height as usize {
        return Err(PerceptionError::InvalidInput(
            "depth data length is not width·height".into(),
        ));
    }
    if let Some(c) = colour {
        if c.len() != 3 * depth.data.len() {
            return Err(PerceptionError::InvalidInput(format!(
                "colour image has {} bytes, expected {} (RGB of the depth size)",
                c.len(),
                3 * depth.data.len()
            )));
        }
    }
    let mut cloud = PointCloud::default();
    for v in 0..depth.height {
        for u in 0..depth.width {
            let i = (v * depth.width + u) as usize;
            let z = depth.data[i];
            if !(z.is_finite() && z > 0.0) {
                continue;
            }
            cloud
                .points
                .push([(u as f32 - k.cx) * z / k.fx, (v as f32 - k.cy) * z / k.fy, z]);
            cloud.pixels.push([u, v]);
            if let Some(c) = colour {
                cloud.colours.push([c[3 * i], c[3 * i + 1], c[3 * i + 2]]);
            }
        }
    }
    Ok(cloud)
}

/// Back-projects a depth image and transforms it into the table (world) frame
/// with the camera extrinsics `camera_to_table` (optical frame → table frame).
pub fn depth_to_table_cloud(
    depth: &DepthImage,
    k: &Intrinsics,
    camera_to_table: &Rigid,
    colour: Option<&[u8]>,
) -> Result<PointCloud> {
    let mut c = depth_to_cloud(depth, k, colour)?;
    c.transform(camera_to_table);
    Ok(c)
}

/// PLY encoding for [`write_ply`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlyFormat {
    /// `format ascii 1.0`.
    Ascii,
    /// `format binary_little_endian 1.0`.
    BinaryLittleEndian,
}

/// Writes a cloud as PLY: `float x y z`, plus `uchar red green blue` if the
/// cloud has colours.
pub fn write_ply(path: &Path, cloud: &PointCloud, format: PlyFormat) -> Result<()> {
    let coloured = !cloud.colours.is_empty();
    if coloured && cloud.colours.len() != cloud.len() {
        return Err(PerceptionError::InvalidInput(
            "cloud has colours for only some points".into(),
        ));
    }
    let mut out = Vec::new();
    let fmt = match format {
        PlyFormat::Ascii => "ascii",
        PlyFormat::BinaryLittleEndian => "binary_little_endian",
    };
    out.extend_from_slice(
        format!(
            "ply\nformat {fmt} 1.0\ncomment afford-perception\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\n",
            cloud.len()
        )
        .as_bytes(),
    );
    if coloured {
        out.extend_from_slice(b"property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    out.extend_from_slice(b"end_header\n");
    for (i, p) in cloud.points.iter().enumerate() {
        match format {
            PlyFormat::Ascii => {
                let mut line = format!("{} {} {}", p[0], p[1], p[2]);
                if coloured {
                    let c = cloud.colours[i];
                    line.push_str(&format!(" {} {} {}", c[0], c[1], c[2]));
                }
                line.push('\n');
                out.extend_from_slice(line.as_bytes());
            }
            PlyFormat::BinaryLittleEndian => {
                for x in p {
                    out.extend_from_slice(&x.to_le_bytes());
                }
                if coloured {
                    out.extend_from_slice(&cloud.colours[i]);
                }
            }
        }
    }
    let mut f = std::fs::File::create(path).map_err(|e| PerceptionError::io(path, e))?;
    f.write_all(&out).map_err(|e| PerceptionError::io(path, e))
}

#[derive(Clone, Copy, Debug)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Scalar> {
        Some(match s {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn read_le(self, b: &[u8]) -> f64 {
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => i16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::U16 => u16::from_le_bytes([b[0], b[1]]) as f64,
            Scalar::I32 => i32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            Scalar::F64 => f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]),
        }
    }
}

#[derive(Debug)]
struct Property {
    name: String,
    /// `Some(count type)` for a list property.
    list: Option<Scalar>,
    ty: Scalar,
}

#[derive(Debug)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

/// Reads a PLY point cloud (ASCII or binary little-endian): the `vertex`
/// element's `x y z` and, if present, `red green blue`. Other elements (faces,
/// …) are skipped. Errors name the file and the element.
pub fn read_ply(path: &Path) -> Result<PointCloud> {
    let file = std::fs::File::open(path).map_err(|e| PerceptionError::io(path, e))?;
    let mut r = BufReader::new(file);
    let err = |element: &str, message: String| PerceptionError::Ply {
        path: path.to_path_buf(),
        element: element.to_string(),
        message,
    };
    let mut line = String::new();
    let read_line = |r: &mut BufReader<std::fs::File>, line: &mut String| -> Result<bool> {
        line.clear();
        let n = r.read_line(line).map_err(|e| PerceptionError::io(path, e))?;
        Ok(n > 0)
    };
    if !read_line(&mut r, &mut line)? || line.trim_end() != "ply" {
        return Err(err("header", "file does not start with `ply`".into()));
    }
    let mut binary = None;
    let mut elements: Vec<Element> = Vec::new();
    loop {
        if !read_line(&mut r, &mut line)? {
            return Err(err("header", "no `end_header`".into()));
        }
        let toks: Vec<&str> = line.split_whitespace().collect();
        match toks.as_slice() {
            ["end_header"] => break,
            ["format", "ascii", _] => binary = Some(false),
            ["format", "binary_little_endian", _] => binary = Some(true),
            ["format", f, ..] => return Err(err("header", format!("unsupported format `{f}`"))),
            ["comment", ..] | ["obj_info", ..] | [] => {}
            ["element", name, count] => {
                let count = count
                    .parse()
                    .map_err(|_| err(name, format!("bad element count `{count}`")))?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    props: vec![],
                });
            }
            ["property", "list", ct, ty, name] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| err("header", "property before any element".into()))?;
                let (Some(ct), Some(ty)) = (Scalar::parse(ct), Scalar::parse(ty)) else {
                    return Err(err(&el.name, format!("unknown type in list property `{name}`")));
                };
                el.props.push(Property {
                    name: name.to_string(),
                    list: Some(ct),
                    ty,
                });
            }
            ["property", ty, name] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| err("header", "property before any element".into()))?;
                let ty = Scalar::parse(ty).ok_or_else(|| err(&el.name, format!("unknown type `{ty}` of `{name}`")))?;
                el.props.push(Property {
                    name: name.to_string(),
                    list: None,
                    ty,
                });
            }
            _ => return Err(err("header", format!("unrecognised header line `{}`", line.trim_end()))),
        }
    }
    let binary = binary.ok_or_else(|| err("header", "no `format` line".into()))?;
    let vi = elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| err("vertex", "no `vertex` element".into()))?;
    let find = |n: &str| elements[vi].props.iter().position(|p| p.name == n && p.list.is_none());
    let (Some(ix), Some(iy), Some(iz)) = (find("x"), find("y"), find("z")) else {
        return Err(err("vertex", "needs scalar properties x, y and z".into()));
    };
    let rgb = match (find("red"), find("green"), find("blue")) {
        (Some(a), Some(b), Some(c)) => Some([a, b, c]),
        _ => None,
    };
    let mut cloud = PointCloud::default();
    let mut rest = Vec::new();
    r.read_to_end(&mut rest).map_err(|e| PerceptionError::io(path, e))?;
    let mut pos = 0usize;
    let mut ascii_lines = if binary {
        None
    } else {
        Some(
            std::str::from_utf8(&rest)
                .map_err(|_| err("body", "ASCII body is not UTF-8".into()))?
                .lines(),
        )
    };
    let mut vals: Vec<f64> = Vec::new();
    for (ei, el) in elements.iter().enumerate() {
        for row in 0..el.count {
            vals.clear();
            if let Some(lines) = ascii_lines.as_mut() {
                let l = lines
                    .next()
                    .ok_or_else(|| err(&el.name, format!("file ends at row {row} of {}", el.count)))?;
                let mut toks = l.split_whitespace();
                let mut next = || -> Result<f64> {
                    let t = toks
                        .next()
                        .ok_or_else(|| err(&el.name, format!("row {row} has too few values")))?;
                    t.parse::<f64>()
                        .map_err(|_| err(&el.name, format!("row {row}: `{t}` is not a number")))
                };
                for p in &el.props {
                    if p.list.is_some() {
                        let n = next()? as usize;
                        for _ in 0..n {
                            next()?;
                        }
                        vals.push(f64::NAN);
                    } else {
                        vals.push(next()?);
                    }
                }
            } else {
                for p in &el.props {
                    let mut take = |t: Scalar| -> Result<f64> {
                        let s = t.size();
                        let b = rest
                            .get(pos..pos + s)
                            .ok_or_else(|| err(&el.name, format!("file ends at row {row} of {}", el.count)))?;
                        pos += s;
                        Ok(t.read_le(b))
                    };
                    if let Some(ct) = p.list {
                        let n = take(ct)?;
                        if !(0.0..=1e9).contains(&n) {
                            return Err(err(&el.name, format!("row {row}: bad list length {n}")));
                        }
                        for _ in 0..n as usize {
                            take(p.ty)?;
                        }
                        vals.push(f64::NAN);
                    } else {
                        vals.push(take(p.ty)?);
                    }
                }
            }
            if ei == vi {
                cloud.points.push([vals[ix] as f32, vals[iy] as f32, vals[iz] as f32]);
                if let Some([a, b, c]) = rgb {
                    cloud.colours.push([vals[a] as u8, vals[b] as u8, vals[c] as u8]);
                }
            }
        }
    }
    Ok(cloud)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn k() -> Intrinsics {
        Intrinsics {
            width: 64,
            height: 48,
            fx: 50.0,
            fy: 52.0,
            cx: 31.5,
            cy: 23.5,
        }
    }

    fn sample_cloud() -> PointCloud {
        PointCloud {
            points: vec![[0.0, 0.0, 1.0], [-1.25, 3.5e-3, 7.0], [1e-7, -2.0, 0.333_333_34]],
            colours: vec![[1, 2, 3], [255, 0, 128], [9, 9, 9]],
            pixels: vec![],
        }
    }

    #[test]
    fn ply_round_trips_ascii_and_binary() {
        let dir = tempfile::tempdir().unwrap();
        for fmt in [PlyFormat::Ascii, PlyFormat::BinaryLittleEndian] {
            let p = dir.path().join(format!("{fmt:?}.ply"));
            let c = sample_cloud();
            write_ply(&p, &c, fmt).unwrap();
            assert_eq!(read_ply(&p).unwrap(), c, "{fmt:?}");
            let bare = PointCloud::from_points(c.points.clone());
            write_ply(&p, &bare, fmt).unwrap();
            assert_eq!(read_ply(&p).unwrap(), bare, "{fmt:?}");
        }
    }

    #[test]
    fn ply_errors_name_file_and_element() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("trunc.ply");
        std::fs::write(&p, "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n").unwrap();
        let e = read_ply(&p).unwrap_err().to_string();
        assert!(e.contains("trunc.ply") && e.contains("vertex"), "{e}");
        let p2 = dir.path().join("nox.ply");
        std::fs::write(
            &p2,
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float y\nend_header\n1\n",
        )
        .unwrap();
        let e = read_ply(&p2).unwrap_err().to_string();
        assert!(e.contains("nox.ply") && e.contains("vertex"), "{e}");
        assert!(matches!(
            read_ply(&dir.path().join("missing.ply")),
            Err(PerceptionError::Io { .. })
        ));
    }

    #[test]
    fn ply_skips_faces_and_reads_doubles() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("mesh.ply");
        let mut b = b"ply\nformat binary_little_endian 1.0\nelement vertex 2\nproperty double x\nproperty double y\nproperty double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n".to_vec();
        for v in [1.0f64, 2.0, 3.0, 4.0, 5.0, 6.0] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        b.push(3);
        for i in [0i32, 1, 1] {
            b.extend_from_slice(&i.to_le_bytes());
        }
        std::fs::write(&p, b).unwrap();
        assert_eq!(read_ply(&p).unwrap().points, vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
    }

    #[test]
    fn rigid_inverse_round_trips() {
        let (s, c) = (0.3f32.sin(), 0.3f32.cos());
        let t = Rigid([
            [c, -s, 0.0, 0.5],
            [s, c, 0.0, -0.2],
            [0.0, 0.0, 1.0, 1.2],
            [0.0, 0.0, 0.0, 1.0],
        ]);
        let p = [0.1, 0.2, 0.3];
        let q = t.inverse().apply(t.apply(p));
        for k in 0..3 {
            assert!((p[k] - q[k]).abs() < 1e-6);
        }
    }

    /// A camera 1 m above the table looking straight down: the depth of the
    /// plane z = 0 back-projects onto z = 0 in the table frame.
    #[test]
    fn synthetic_plane_back_projects_to_the_plane() {
        let k = k();
        // Optical frame: x right, y down, z forward = world −z; camera at (0.2, 0.1, 1.0).
        let cam_to_table = Rigid([
            [1.0, 0.0, 0.0, 0.2],
            [0.0, -1.0, 0.0, 0.1],
            [0.0, 0.0, -1.0, 1.0],
            [0.0, 0.0, 0.0, 1.0],
        ]);
        let mut data = vec![1.0f32; (k.width * k.height) as usize];
        data[5] = 0.0;
        data[7] = f32::NAN;
        let d = DepthImage::new(k.width, k.height, data).unwrap();
        let c = depth_to_table_cloud(&d, &k, &cam_to_table, None).unwrap();
        assert_eq!(c.len(), (k.width * k.height) as usize - 2);
        assert!(c.points.iter().all(|p| p[2].abs() < 1e-6));
        // Tilted camera: rotate 30° about the optical x axis; ray-plane intersection for depth.
        let a = 30f32.to_radians();
        let r = nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, -1.0)
            * nalgebra::Matrix3::new(1.0, 0.0, 0.0, 0.0, a.cos(), -a.sin(), 0.0, a.sin(), a.cos());
        let t = Rigid([
            [r[(0, 0)], r[(0, 1)], r[(0, 2)], 0.0],
            [r[(1, 0)], r[(1, 1)], r[(1, 2)], 0.0],
            [r[(2, 0)], r[(2, 1)], r[(2, 2)], 0.8],
            [0.0, 0.0, 0.0, 1.0],
        ]);
        let mut data = Vec::new();
        for v in 0..k.height {
            for u in 0..k.width {
                let dir = nalgebra::Vector3::new((u as f32 - k.cx) / k.fx, (v as f32 - k.cy) / k.fy, 1.0);
                let w = r * dir; // world direction per unit depth
                data.push(if w.z < 0.0 { -0.8 / w.z } else { f32::NAN });
            }
        }
        let d = DepthImage::new(k.width, k.height, data).unwrap();
        let c = depth_to_table_cloud(&d, &k, &t, None).unwrap();
        assert!(!c.is_empty());
        assert!(c.points.iter().all(|p| p[2].abs() < 1e-5), "all points on z = 0");
    }

    #[test]
    fn back_projection_projects_back_to_its_pixel() {
        let k = k();
        let mm: Vec<u16> = (0..k.width * k.height)
            .map(|i| if i % 7 == 0 { 0 } else { 500 + (i % 300) as u16 })
            .collect();
        let d = DepthImage::from_millimetres(k.width, k.height, &mm).unwrap();
        let c = depth_to_cloud(&d, &k, None).unwrap();
        assert_eq!(c.len(), mm.iter().filter(|&&m| m > 0).count());
        for (p, [u, v]) in c.points.iter().zip(&c.pixels) {
            let (pu, pv) = k.project(*p).unwrap();
            assert!((pu - *u as f32).abs() < 1e-3 && (pv - *v as f32).abs() < 1e-3);
        }
    }

    #[test]
    fn background_subtraction_keeps_what_changed() {
        let bg = DepthImage::new(3, 1, vec![1.0, 1.0, f32::NAN]).unwrap();
        let d = DepthImage::new(3, 1, vec![1.001, 0.9, 0.8]).unwrap();
        let f = d.subtract_background(&bg, 0.005).unwrap();
        assert!(f.data[0].is_nan());
        assert_eq!(&f.data[1..], &[0.9, 0.8]);
        assert!(d
            .subtract_background(&DepthImage::new(1, 1, vec![1.0]).unwrap(), 0.01)
            .is_err());
    }

    #[test]
    fn bad_inputs_are_errors() {
        let k = k();
        assert!(DepthImage::new(2, 2, vec![1.0; 3]).is_err());
        let d = DepthImage::new(2, 2, vec![1.0; 4]).unwrap();
        assert!(depth_to_cloud(&d, &k, None).is_err());
        let k0 = Intrinsics { fx: 0.0, ..k };
        let d = DepthImage::new(k.width, k.height, vec![1.0; (k.width * k.height) as usize]).unwrap();
        assert!(depth_to_cloud(&d, &k0, None).is_err());
        assert!(depth_to_cloud(&d, &k, Some(&[0u8; 3])).is_err());
    }
}
