//! Particle state as legacy VTK files (binary POLYDATA: points, one vertex cell per particle,
//! point data), which ParaView and VisIt open directly. Written atomically.

use std::path::Path;

use crate::sim::Snapshot;

/// The point-data arrays written, in order: (name, components).
pub const ARRAYS: [(&str, usize); 9] = [
    ("velocity", 3),
    ("density", 1),
    ("pressure", 1),
    ("concentration", 1),
    ("temperature", 1),
    ("mass_weight", 1),
    ("surface", 1),
    ("surface_area", 1),
    ("material", 1),
];

fn push_f32s(out: &mut Vec<u8>, values: impl Iterator<Item = f32>) {
    for v in values {
        out.extend_from_slice(&v.to_be_bytes());
    }
    out.push(b'\n');
}

/// Encodes a snapshot as a binary legacy VTK file.
pub fn encode_vtk(s: &Snapshot, title: &str) -> Vec<u8> {
    let n = s.position.len();
    let mut out = Vec::with_capacity(n * 4 * 20 + 1024);
    let title: String = title.chars().filter(|c| *c != '\n').take(200).collect();
    out.extend_from_slice(
        format!(
            "# vtk DataFile Version 3.0\n{title}\nBINARY\nDATASET POLYDATA\nPOINTS {n} float\n"
        )
        .as_bytes(),
    );
    push_f32s(&mut out, s.position.iter().flat_map(|p| [p.x, p.y, p.z]));
    out.extend_from_slice(format!("VERTICES {n} {}\n", 2 * n).as_bytes());
    for i in 0..n as u32 {
        out.extend_from_slice(&1u32.to_be_bytes());
        out.extend_from_slice(&i.to_be_bytes());
    }
    out.push(b'\n');
    out.extend_from_slice(format!("POINT_DATA {n}\n").as_bytes());
    out.extend_from_slice(b"VECTORS velocity float\n");
    push_f32s(&mut out, s.velocity.iter().flat_map(|v| [v.x, v.y, v.z]));
    let scalar = |out: &mut Vec<u8>, name: &str, values: Vec<f32>| {
        out.extend_from_slice(format!("SCALARS {name} float 1\nLOOKUP_TABLE default\n").as_bytes());
        push_f32s(out, values.into_iter());
    };
    scalar(&mut out, "density", s.fields.iter().map(|f| f.x).collect());
    scalar(&mut out, "pressure", s.fields.iter().map(|f| f.y).collect());
    scalar(&mut out, "concentration", s.concentration.clone());
    scalar(&mut out, "temperature", s.temperature.clone());
    scalar(
        &mut out,
        "mass_weight",
        s.position.iter().map(|p| p.w).collect(),
    );
    scalar(&mut out, "surface", s.fields.iter().map(|f| f.w).collect());
    scalar(&mut out, "surface_area", s.jd.iter().map(|j| j.w).collect());
    scalar(
        &mut out,
        "material",
        s.material.iter().map(|&m| m as f32).collect(),
    );
    out
}

/// Writes `dir/particles_NNNNN.vtk` atomically.
pub fn write_vtk(dir: &Path, frame: u32, s: &Snapshot, title: &str) -> anyhow::Result<()> {
    use anyhow::Context;
    // The I/O error stays in the chain: it makes the exit code an output failure (5).
    std::fs::create_dir_all(dir)
        .with_context(|| format!("creating export directory {}", dir.display()))?;
    let path = dir.join(format!("particles_{frame:05}.vtk"));
    crate::output::write_atomic(&path, &encode_vtk(s, title))
        .with_context(|| format!("writing {}", path.display()))
}

/// A VTK file read back: points and the named scalar and vector arrays.
#[derive(Debug, Default)]
pub struct VtkParticles {
    pub points: Vec<[f32; 3]>,
    pub arrays: Vec<(String, Vec<f32>)>,
}

/// Reads what [`encode_vtk`] writes (binary legacy POLYDATA with float points, VERTICES and
/// float SCALARS / VECTORS), checking the structure on the way.
pub fn decode_vtk(bytes: &[u8]) -> Result<VtkParticles, String> {
    let mut pos = 0;
    let line = |pos: &mut usize| -> Result<String, String> {
        let end = bytes[*pos..]
            .iter()
            .position(|&b| b == b'\n')
            .ok_or("unexpected end of file")?;
        let l = String::from_utf8_lossy(&bytes[*pos..*pos + end]).to_string();
        *pos += end + 1;
        Ok(l)
    };
    let floats = |pos: &mut usize, count: usize| -> Result<Vec<f32>, String> {
        let end = *pos + 4 * count;
        if end > bytes.len() {
            return Err("array runs past the end of the file".into());
        }
        let v = bytes[*pos..end]
            .chunks_exact(4)
            .map(|c| f32::from_be_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        *pos = end + 1;
        Ok(v)
    };
    if !line(&mut pos)?.starts_with("# vtk DataFile") {
        return Err("not a VTK file".into());
    }
    line(&mut pos)?;
    if line(&mut pos)? != "BINARY" || line(&mut pos)? != "DATASET POLYDATA" {
        return Err("expected BINARY POLYDATA".into());
    }
    let header = line(&mut pos)?;
    let n: usize = header
        .strip_prefix("POINTS ")
        .and_then(|r| r.split_whitespace().next())
        .and_then(|c| c.parse().ok())
        .ok_or(format!("bad POINTS line `{header}`"))?;
    let p = floats(&mut pos, 3 * n)?;
    let mut out = VtkParticles {
        points: p.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
        arrays: Vec::new(),
    };
    let verts = line(&mut pos)?;
    if verts != format!("VERTICES {n} {}", 2 * n) {
        return Err(format!("bad VERTICES line `{verts}`"));
    }
    pos += 8 * n + 1;
    if line(&mut pos)? != format!("POINT_DATA {n}") {
        return Err("missing POINT_DATA".into());
    }
    while pos < bytes.len() {
        let l = line(&mut pos)?;
        let words: Vec<&str> = l.split_whitespace().collect();
        match words.as_slice() {
            ["VECTORS", name, "float"] => {
                out.arrays
                    .push((name.to_string(), floats(&mut pos, 3 * n)?));
            }
            ["SCALARS", name, "float", "1"] => {
                line(&mut pos)?;
                out.arrays.push((name.to_string(), floats(&mut pos, n)?));
            }
            _ => return Err(format!("unexpected line `{l}`")),
        }
    }
    Ok(out)
}
