//! VTK snapshots of the particles, for ParaView: XML poly data (`.vtp`, binary) with a
//! `.pvd` collection carrying the times, and the older ASCII legacy format.

use std::io::Write;
use std::path::Path;

use nalgebra::SVector;

use crate::error::FluidError;

/// Writes an ASCII legacy `.vtk` poly-data file of points with `pressure`, `density`
/// and `velocity`, in the tank frame (x along the bottom, y up, origin O). The roll
/// angle `phi` is stated in the header line.
pub fn write_vtk<const D: usize>(path: &Path, t: f64, phi: f64, x: &[SVector<f64, D>], v: &[SVector<f64, D>], rho: &[f64], p: &[f64])
    -> Result<(), FluidError> {
    let io = |source| FluidError::Io { path: path.to_path_buf(), source };
    let mut s = String::with_capacity(x.len() * 96 + 512);
    use std::fmt::Write as _;
    let n = x.len();
    let c3 = |v: &SVector<f64, D>, k: usize| if k < D { v[k] } else { 0.0 };
    let _ = writeln!(s, "# vtk DataFile Version 3.0\nslosh SPH particles, tank frame, t = {t} s, phi = {phi} rad\nASCII\nDATASET POLYDATA");
    let _ = writeln!(s, "POINTS {n} double");
    for p in x {
        let _ = writeln!(s, "{} {} {}", c3(p, 0), c3(p, 1), c3(p, 2));
    }
    let _ = writeln!(s, "VERTICES {n} {}", 2 * n);
    for i in 0..n {
        let _ = writeln!(s, "1 {i}");
    }
    let _ = writeln!(s, "POINT_DATA {n}\nSCALARS pressure double 1\nLOOKUP_TABLE default");
    for q in p {
        let _ = writeln!(s, "{q}");
    }
    let _ = writeln!(s, "SCALARS density double 1\nLOOKUP_TABLE default");
    for q in rho {
        let _ = writeln!(s, "{q}");
    }
    let _ = writeln!(s, "VECTORS velocity double");
    for q in v {
        let _ = writeln!(s, "{} {} {}", c3(q, 0), c3(q, 1), c3(q, 2));
    }
    let mut f = std::fs::File::create(path).map_err(io)?;
    f.write_all(s.as_bytes()).map_err(io)
}

/// Standard base64 (RFC 4648, with padding), for the binary data arrays of VTK XML.
fn base64(bytes: &[u8]) -> String {
    const T: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for c in bytes.chunks(3) {
        let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= c.len() {
                s.push(T[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// One binary (base64) data array of a VTK XML file with `header_type="UInt64"`: the
/// byte count, then the little-endian values, encoded together.
fn data_array(s: &mut String, ty: &str, name: &str, components: usize, raw: &[u8]) {
    use std::fmt::Write as _;
    let mut b = Vec::with_capacity(8 + raw.len());
    b.extend_from_slice(&(raw.len() as u64).to_le_bytes());
    b.extend_from_slice(raw);
    let name = if name.is_empty() { String::new() } else { format!(" Name=\"{name}\"") };
    let _ = writeln!(s, "<DataArray type=\"{ty}\"{name} NumberOfComponents=\"{components}\" format=\"binary\">{}</DataArray>", base64(&b));
}

fn f64_bytes(v: impl Iterator<Item = f64>) -> Vec<u8> {
    v.flat_map(|x| x.to_le_bytes()).collect()
}

/// A point field of a `.vtp` file: scalars or 3-vectors.
pub enum PointField<'a, const D: usize> {
    /// One value per point.
    Scalar(&'a str, &'a [f64]),
    /// One vector per point (written with three components; z = 0 in 2D).
    Vector(&'a str, &'a [SVector<f64, D>]),
}

/// Writes a VTK XML poly-data file (`.vtp`, binary base64 data, one vertex cell per
/// point) of the points `x` with `fields`, in the tank frame (x along the bottom, y up,
/// z front to back, origin O; z = 0 in 2D). The time and the roll angle are field data
/// (`TimeValue` [s], `phi` [rad]).
pub fn write_vtp<const D: usize>(path: &Path, t: f64, phi: f64, x: &[SVector<f64, D>], fields: &[PointField<'_, D>]) -> Result<(), FluidError> {
    use std::fmt::Write as _;
    let io = |source| FluidError::Io { path: path.to_path_buf(), source };
    let n = x.len();
    let c3 = |v: &SVector<f64, D>| {
        let v = *v;
        (0..3).map(move |k| if k < D { v[k] } else { 0.0 })
    };
    let mut s = String::with_capacity(n * 100 + 1024);
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PolyData>\n");
    let _ = writeln!(
        s,
        "<FieldData>\n<DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{t:e}</DataArray>\n\
         <DataArray type=\"Float64\" Name=\"phi\" NumberOfTuples=\"1\" format=\"ascii\">{phi:e}</DataArray>\n</FieldData>"
    );
    let _ = writeln!(s, "<Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\">");
    s.push_str("<Points>\n");
    data_array(&mut s, "Float64", "", 3, &f64_bytes(x.iter().flat_map(c3)));
    s.push_str("</Points>\n<Verts>\n");
    let conn: Vec<u8> = (0..n as i64).flat_map(|i| i.to_le_bytes()).collect();
    let offs: Vec<u8> = (1..=n as i64).flat_map(|i| i.to_le_bytes()).collect();
    data_array(&mut s, "Int64", "connectivity", 1, &conn);
    data_array(&mut s, "Int64", "offsets", 1, &offs);
    s.push_str("</Verts>\n<PointData>\n");
    for f in fields {
        match f {
            PointField::Scalar(name, v) => data_array(&mut s, "Float64", name, 1, &f64_bytes(v.iter().copied())),
            PointField::Vector(name, v) => data_array(&mut s, "Float64", name, 3, &f64_bytes(v.iter().flat_map(c3))),
        }
    }
    s.push_str("</PointData>\n</Piece>\n</PolyData>\n</VTKFile>\n");
    let mut f = std::fs::File::create(path).map_err(io)?;
    f.write_all(s.as_bytes()).map_err(io)
}

/// Writes a ParaView collection (`.pvd`): for each `(time, file)` the particle file as
/// part 0 and, if given, the static `walls` file as part 1 of the same time step, so
/// that ParaView opens the run as one animated series with the tank's walls.
pub fn write_pvd(path: &Path, steps: &[(f64, String)], walls: Option<&str>) -> Result<(), FluidError> {
    use std::fmt::Write as _;
    let io = |source| FluidError::Io { path: path.to_path_buf(), source };
    let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"1.0\" byte_order=\"LittleEndian\">\n<Collection>\n");
    for (t, file) in steps {
        let _ = writeln!(s, "<DataSet timestep=\"{t:e}\" group=\"\" part=\"0\" name=\"liquid\" file=\"{file}\"/>");
        if let Some(w) = walls {
            let _ = writeln!(s, "<DataSet timestep=\"{t:e}\" group=\"\" part=\"1\" name=\"walls\" file=\"{w}\"/>");
        }
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    std::fs::write(path, s).map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unbase64(s: &str) -> Vec<u8> {
        let val = |c: u8| match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            _ => 63,
        };
        let mut out = Vec::new();
        for q in s.as_bytes().chunks(4) {
            let pad = q.iter().filter(|&&c| c == b'=').count();
            let n = q.iter().fold(0u32, |n, &c| (n << 6) | if c == b'=' { 0 } else { u32::from(val(c)) });
            out.extend_from_slice(&n.to_be_bytes()[1..4 - pad]);
        }
        out
    }

    /// A 3D `.vtp` and its `.pvd` parse as XML (quick-xml), and the binary points and
    /// velocities decode back to the values written, after their UInt64 byte counts.
    #[test]
    fn vtp_and_pvd_parse_back() {
        use nalgebra::Vector3;
        use quick_xml::events::Event;
        let dir = std::env::temp_dir().join(format!("slosh_vtk_test_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let x = vec![Vector3::new(0.1, -0.2, 0.03), Vector3::new(-0.4, 0.5, -0.01)];
        let v = vec![Vector3::new(1.0, 2.0, 3.0), Vector3::new(-1.0, -2.0, -3.0)];
        let p = vec![10.0, 20.0];
        write_vtp(&dir.join("a.vtp"), 0.5, 0.1, &x, &[PointField::Scalar("pressure", &p), PointField::Vector("velocity", &v)]).unwrap();
        write_pvd(&dir.join("a.pvd"), &[(0.0, "a.vtp".into()), (0.5, "a.vtp".into())], Some("w.vtp")).unwrap();
        let text = std::fs::read_to_string(dir.join("a.vtp")).unwrap();
        let mut r = quick_xml::Reader::from_str(&text);
        let (mut arrays, mut name, mut piece) = (Vec::new(), String::new(), 0);
        loop {
            match r.read_event().unwrap() {
                Event::Start(e) => {
                    let attr = |k: &[u8]| e.attributes().flatten().find(|a| a.key.as_ref() == k).map(|a| String::from_utf8(a.value.to_vec()).unwrap());
                    if e.name().as_ref() == b"Piece" {
                        piece = attr(b"NumberOfPoints").unwrap().parse().unwrap();
                    }
                    if e.name().as_ref() == b"DataArray" && attr(b"format").as_deref() == Some("binary") {
                        name = attr(b"Name").unwrap_or_else(|| "Points".into());
                    }
                }
                Event::Text(t) if !name.is_empty() => {
                    arrays.push((std::mem::take(&mut name), unbase64(t.unescape().unwrap().trim())));
                }
                Event::Eof => break,
                _ => {}
            }
        }
        assert_eq!(piece, 2);
        let get = |n: &str| -> Vec<f64> {
            let b = &arrays.iter().find(|a| a.0 == n).unwrap().1;
            let len = u64::from_le_bytes(b[..8].try_into().unwrap()) as usize;
            assert_eq!(len, b.len() - 8);
            b[8..].chunks(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect()
        };
        assert_eq!(get("Points"), vec![0.1, -0.2, 0.03, -0.4, 0.5, -0.01]);
        assert_eq!(get("velocity"), vec![1.0, 2.0, 3.0, -1.0, -2.0, -3.0]);
        assert_eq!(get("pressure"), p);
        let pvd = std::fs::read_to_string(dir.join("a.pvd")).unwrap();
        let mut r = quick_xml::Reader::from_str(&pvd);
        let mut sets = 0;
        loop {
            match r.read_event().unwrap() {
                Event::Empty(e) if e.name().as_ref() == b"DataSet" => sets += 1,
                Event::Eof => break,
                _ => {}
            }
        }
        assert_eq!(sets, 4);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (i, o) in [("", ""), ("f", "Zg=="), ("fo", "Zm8="), ("foo", "Zm9v"), ("foob", "Zm9vYg=="), ("fooba", "Zm9vYmE="), ("foobar", "Zm9vYmFy")] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }
}
