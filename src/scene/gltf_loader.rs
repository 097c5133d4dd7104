//! glTF 2.0 (.gltf with external or base64 data, .glb) into a [`Model`].
//!
//! The default scene's node tree is flattened: every mesh instance becomes its own primitive in
//! world space, so instanced meshes get separate irradiance-atlas cells. Skins load in their bind
//! pose; cameras, lights and animations are ignored.
//!
//! Roughness: glTF's perceptual roughness r squares to the GGX α, and a Beckmann m of the same
//! value gives nearly the same highlight, so m = clamp(r², 0.08, 1). glTF's default
//! roughnessFactor (1.0) is what exporters write when the artist set nothing; read as m = 1 it would
//! turn skin to chalk, so r ≥ 0.999 is treated as "not given" (`None`: the renderer's default).

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};

use super::load::LoadError;
use super::mesh::{Material, Model, Primitive, Texture, Vertex};

/// Parses glTF or GLB `bytes` (read from `path`; external URIs resolve against its folder).
/// The model is not finalized: [`super::load::load_model`] does that after validation.
pub fn load_gltf(path: &Path, bytes: &[u8]) -> Result<Model, LoadError> {
    let fail = |message: String| LoadError::Gltf {
        path: path.into(),
        message,
    };
    if bytes.starts_with(b"glTF") {
        check_glb_header(bytes).map_err(fail)?;
    }
    let gltf::Gltf { document, blob } =
        gltf::Gltf::from_slice(bytes).map_err(|e| fail(e.to_string()))?;
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    let buffers = gltf::import_buffers(&document, Some(base), blob)
        .map_err(|e| fail(format!("cannot load its buffers: {e}")))?;

    let mut loader = Loader {
        path,
        base,
        buffers: &buffers,
        images: vec![None; document.images().len()],
        specular_images: HashMap::new(),
        model: Model {
            name: model_name(path),
            ..Default::default()
        },
        default_material: None,
    };
    for material in document.materials() {
        let m = loader.material(&material);
        loader.model.materials.push(m);
    }

    let roots: Vec<gltf::Node> = match document
        .default_scene()
        .or_else(|| document.scenes().next())
    {
        Some(scene) => scene.nodes().collect(),
        None => {
            let mut is_child = vec![false; document.nodes().len()];
            for n in document.nodes() {
                for c in n.children() {
                    is_child[c.index()] = true;
                }
            }
            document.nodes().filter(|n| !is_child[n.index()]).collect()
        }
    };
    for root in roots {
        loader.node(&root, Mat4::IDENTITY, 0)?;
    }
    if document.animations().len() > 0 {
        loader.model.warnings.push(format!(
            "{}: animations ignored (static bind pose)",
            path.display()
        ));
    }
    Ok(loader.model)
}

fn model_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "model".into())
}

/// The gltf crate reports a cut-off GLB as a generic parse error; say plainly what is wrong.
fn check_glb_header(bytes: &[u8]) -> Result<(), String> {
    if bytes.len() < 12 {
        return Err(format!(
            "truncated GLB: {} bytes, shorter than the 12-byte header",
            bytes.len()
        ));
    }
    let word = |i: usize| u32::from_le_bytes([bytes[i], bytes[i + 1], bytes[i + 2], bytes[i + 3]]);
    let (version, length) = (word(4), word(8) as usize);
    if version != 2 {
        return Err(format!("GLB version {version}; only glTF 2.0 is supported"));
    }
    if bytes.len() < length {
        return Err(format!(
            "truncated GLB: the header says {length} bytes but the file has {}; re-export or \
             re-download it",
            bytes.len()
        ));
    }
    Ok(())
}

/// Node trees deeper than this are cyclic or hostile (glTF forbids cycles; the gltf crate does not
/// check).
const MAX_NODE_DEPTH: usize = 256;

struct Loader<'a> {
    path: &'a Path,
    base: &'a Path,
    buffers: &'a [gltf::buffer::Data],
    /// Decoded images by glTF image index, shared by every material that uses them.
    images: Vec<Option<Arc<Texture>>>,
    /// KHR_materials_specular stores its strength in alpha; moved to R = G = B for our slot.
    /// Keyed by (image, specularFactor bits): the factor is baked into the map.
    specular_images: HashMap<(usize, u32), Arc<Texture>>,
    model: Model,
    default_material: Option<usize>,
}

impl Loader<'_> {
    fn warn(&mut self, message: String) {
        self.model
            .warnings
            .push(format!("{}: {message}", self.path.display()));
    }

    fn image(&mut self, texture: gltf::Texture) -> Option<Arc<Texture>> {
        let image = texture.source();
        let index = image.index();
        if let Some(t) = &self.images[index] {
            return Some(t.clone());
        }
        let name = image
            .name()
            .map(str::to_owned)
            .or_else(|| match image.source() {
                gltf::image::Source::Uri { uri, .. } if !uri.starts_with("data:") => {
                    Some(uri.to_owned())
                }
                _ => None,
            })
            .unwrap_or_else(|| format!("image#{index}"));
        match gltf::image::Data::from_source(image.source(), Some(self.base), self.buffers) {
            Ok(data) => match to_rgba8(&data) {
                Some(rgba8) => {
                    let t = Arc::new(Texture {
                        name,
                        width: data.width,
                        height: data.height,
                        rgba8,
                    });
                    self.images[index] = Some(t.clone());
                    Some(t)
                }
                None => {
                    self.warn(format!(
                        "image '{name}': pixel data does not match its size; ignored"
                    ));
                    None
                }
            },
            Err(e) => {
                self.warn(format!("image '{name}' cannot be decoded ({e}); ignored"));
                None
            }
        }
    }

    fn material(&mut self, m: &gltf::Material) -> Material {
        let pbr = m.pbr_metallic_roughness();
        let name = m
            .name()
            .map(str::to_owned)
            .unwrap_or_else(|| format!("material#{}", m.index().unwrap_or(0)));
        let r = pbr.roughness_factor();
        let specular = m.specular().and_then(|s| {
            let factor = s.specular_factor().clamp(0.0, 1.0);
            match s.specular_texture() {
                Some(info) => {
                    let index = info.texture().source().index();
                    if let Some(t) = self.specular_images.get(&(index, factor.to_bits())) {
                        return Some(t.clone());
                    }
                    let t = self.image(info.texture())?;
                    let rgba8 = t
                        .rgba8
                        .chunks_exact(4)
                        .flat_map(|px| {
                            let v = (px[3] as f32 * factor).round() as u8;
                            [v, v, v, 255]
                        })
                        .collect();
                    let t = Arc::new(Texture {
                        name: format!("{} (specular from alpha)", t.name),
                        width: t.width,
                        height: t.height,
                        rgba8,
                    });
                    self.specular_images
                        .insert((index, factor.to_bits()), t.clone());
                    Some(t)
                }
                None if factor < 1.0 => {
                    let v = (factor * 255.0).round() as u8;
                    Some(Arc::new(Texture {
                        name: format!("{name} specularFactor"),
                        width: 1,
                        height: 1,
                        rgba8: vec![v, v, v, 255],
                    }))
                }
                None => None,
            }
        });
        let base_color = pbr.base_color_texture();
        if let Some(info) = &base_color {
            if info.tex_coord() != 0 {
                self.warn(format!(
                    "material '{name}': baseColorTexture uses TEXCOORD_{}; only TEXCOORD_0 is read",
                    info.tex_coord()
                ));
            }
            if info.texture_transform().is_some() {
                self.warn(format!(
                    "material '{name}': KHR_texture_transform is ignored; the albedo may be misplaced"
                ));
            }
        }
        Material {
            base_color: pbr.base_color_factor(),
            albedo: base_color.and_then(|i| self.image(i.texture())),
            normal: m.normal_texture().and_then(|i| self.image(i.texture())),
            specular,
            roughness: (r < 0.999).then(|| (r * r).clamp(0.08, 1.0)),
            name,
        }
    }

    fn material_index(&mut self, m: &gltf::Material) -> usize {
        if let Some(i) = m.index() {
            return i;
        }
        *self.default_material.get_or_insert_with(|| {
            self.model.materials.push(Material::default());
            self.model.materials.len() - 1
        })
    }

    fn node(&mut self, node: &gltf::Node, parent: Mat4, depth: usize) -> Result<(), LoadError> {
        if depth > MAX_NODE_DEPTH {
            return Err(LoadError::Gltf {
                path: self.path.into(),
                message: format!("node tree deeper than {MAX_NODE_DEPTH} (a cycle?)"),
            });
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        if let Some(mesh) = node.mesh() {
            let node_name = node
                .name()
                .map(str::to_owned)
                .unwrap_or_else(|| format!("node#{}", node.index()));
            let mesh_name = mesh
                .name()
                .map(str::to_owned)
                .unwrap_or_else(|| format!("mesh#{}", mesh.index()));
            for prim in mesh.primitives() {
                let name = format!("{mesh_name}/{}@{node_name}", prim.index());
                self.primitive(&prim, name, world);
            }
        }
        for child in node.children() {
            self.node(&child, world, depth + 1)?;
        }
        Ok(())
    }

    fn primitive(&mut self, prim: &gltf::Primitive, name: String, world: Mat4) {
        use gltf::mesh::Mode;
        let buffers = self.buffers;
        let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let Some(positions) = reader.read_positions() else {
            self.warn(format!("primitive '{name}' has no POSITION; skipped"));
            return;
        };
        let mut vertices: Vec<Vertex> = positions
            .map(|p| Vertex {
                position: p,
                ..Default::default()
            })
            .collect();
        let n = vertices.len();

        let normals: Option<Vec<[f32; 3]>> = reader.read_normals().map(Iterator::collect);
        let mut has_normals = normals.as_ref().is_some_and(|v| v.len() == n);
        if let (true, Some(normals)) = (has_normals, &normals) {
            for (v, &nrm) in vertices.iter_mut().zip(normals) {
                v.normal = nrm;
            }
        }
        let tangents: Option<Vec<[f32; 4]>> = reader.read_tangents().map(Iterator::collect);
        let mut has_tangents = has_normals && tangents.as_ref().is_some_and(|v| v.len() == n);
        if let (true, Some(tangents)) = (has_tangents, &tangents) {
            for (v, &t) in vertices.iter_mut().zip(tangents) {
                v.tangent = t;
            }
        }
        let uvs: Option<Vec<[f32; 2]>> = reader.read_tex_coords(0).map(|t| t.into_f32().collect());
        let has_uv = uvs.as_ref().is_some_and(|v| v.len() == n);
        if let (true, Some(uvs)) = (has_uv, &uvs) {
            for (v, &uv) in vertices.iter_mut().zip(uvs) {
                v.uv = uv;
            }
        }

        let raw: Vec<u32> = match reader.read_indices() {
            Some(i) => i.into_u32().collect(),
            None => (0..n as u32).collect(),
        };
        let mut indices: Vec<u32> = match prim.mode() {
            Mode::Triangles => raw[..raw.len() - raw.len() % 3].to_vec(),
            Mode::TriangleStrip => (0..raw.len().saturating_sub(2))
                .flat_map(|i| {
                    // Every other strip triangle is reversed to keep the winding consistent.
                    if i % 2 == 0 {
                        [raw[i], raw[i + 1], raw[i + 2]]
                    } else {
                        [raw[i + 1], raw[i], raw[i + 2]]
                    }
                })
                .collect(),
            Mode::TriangleFan => (1..raw.len().saturating_sub(1))
                .flat_map(|i| [raw[0], raw[i], raw[i + 1]])
                .collect(),
            mode => {
                self.warn(format!(
                    "primitive '{name}' is {mode:?}, not triangles; skipped"
                ));
                return;
            }
        };

        let linear = Mat3::from_mat4(world);
        let det = linear.determinant();
        let normal_matrix = if det.abs() > f32::MIN_POSITIVE {
            linear.inverse().transpose()
        } else {
            linear
        };
        for v in &mut vertices {
            v.position = world.transform_point3(Vec3::from(v.position)).into();
            if has_normals {
                match (normal_matrix * Vec3::from(v.normal)).try_normalize() {
                    Some(nrm) => v.normal = nrm.into(),
                    None => has_normals = false,
                }
            }
            if has_tangents {
                let t = Vec4::from(v.tangent);
                match (linear * t.truncate()).try_normalize() {
                    Some(xyz) => {
                        let w = if t.w < 0.0 { -1.0 } else { 1.0 };
                        v.tangent = xyz.extend(if det < 0.0 { -w } else { w }).into();
                    }
                    None => has_tangents = false,
                }
            }
        }
        if det < 0.0 {
            for tri in indices.chunks_exact_mut(3) {
                tri.swap(1, 2);
            }
        }
        if normals.is_some() && !has_normals {
            self.warn(format!("primitive '{name}': unusable NORMALs; recomputed"));
        }
        if tangents.is_some() && has_normals && !has_tangents {
            self.warn(format!(
                "primitive '{name}': unusable TANGENTs; regenerated"
            ));
        }
        if !has_normals {
            has_tangents = false;
        }

        let material = self.material_index(&prim.material());
        self.model.primitives.push(Primitive {
            name,
            vertices,
            indices,
            material,
            has_uv,
            has_normals,
            has_tangents,
        });
    }
}

/// gltf hands images over in their decoded layout; the renderer wants RGBA8. Grey images spread
/// to R = G = B, 16-bit and float channels are rounded to 8 bits. None if the buffer is short.
fn to_rgba8(data: &gltf::image::Data) -> Option<Vec<u8>> {
    use gltf::image::Format;
    let pixels = data.width as usize * data.height as usize;
    let (channels, bytes_per_channel) = match data.format {
        Format::R8 => (1, 1),
        Format::R8G8 => (2, 1),
        Format::R8G8B8 => (3, 1),
        Format::R8G8B8A8 => (4, 1),
        Format::R16 => (1, 2),
        Format::R16G16 => (2, 2),
        Format::R16G16B16 => (3, 2),
        Format::R16G16B16A16 => (4, 2),
        Format::R32G32B32FLOAT => (3, 4),
        Format::R32G32B32A32FLOAT => (4, 4),
    };
    let stride = channels * bytes_per_channel;
    if data.pixels.len() < pixels * stride {
        return None;
    }
    let channel = |px: &[u8], c: usize| -> u8 {
        let b = &px[c * bytes_per_channel..(c + 1) * bytes_per_channel];
        match bytes_per_channel {
            1 => b[0],
            2 => ((u16::from_ne_bytes([b[0], b[1]]) as u32 * 255 + 32767) / 65535) as u8,
            _ => {
                (f32::from_ne_bytes([b[0], b[1], b[2], b[3]]).clamp(0.0, 1.0) * 255.0).round() as u8
            }
        }
    };
    let mut out = Vec::with_capacity(pixels * 4);
    for px in data.pixels.chunks_exact(stride).take(pixels) {
        let rgba = match channels {
            // Grey (+ alpha): image decodes Luma / LumaA into these layouts.
            1 => {
                let l = channel(px, 0);
                [l, l, l, 255]
            }
            2 => {
                let l = channel(px, 0);
                [l, l, l, channel(px, 1)]
            }
            3 => [channel(px, 0), channel(px, 1), channel(px, 2), 255],
            _ => [
                channel(px, 0),
                channel(px, 1),
                channel(px, 2),
                channel(px, 3),
            ],
        };
        out.extend_from_slice(&rgba);
    }
    Some(out)
}
