//! glTF 2.0 (.gltf with external or base64 data, .glb) into a [`Model`].
//!
//! The default scene's node tree is flattened: every mesh instance becomes its own primitive in
//! world space, so instanced meshes get separate irradiance-atlas cells. Where the file has skins,
//! morph targets or animations the model also gets a [`Rig`]: a primitive that moves (skinned,
//! morphing, or below an animated node) keeps its mesh-local bind shape in its
//! [`crate::scene::animation::Deformable`] and is drawn deformed at the rest pose; the others
//! keep their world transform baked in. Cameras and lights are ignored.
//!
//! Roughness: glTF's perceptual roughness r squares to the GGX α, and a Beckmann m of the same
//! value gives nearly the same highlight, so m = clamp(r², 0.08, 1). glTF's default
//! roughnessFactor (1.0) is what exporters write when the artist set nothing; read as m = 1 it would
//! turn skin to chalk, so r ≥ 0.999 is treated as "not given" (`None`: the renderer's default).

#![warn(missing_docs)]

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};

use super::animation::gltf::{RigSource, is_skinned, read_primitive_rig, read_rig};
use super::animation::{Deformable, Rig};
use super::load::{LoadError, decode_image};
use super::mesh::{AlphaMode, Material, Model, Primitive, Texture, Vertex, printable_name};

mod buffers;
use buffers::{check_glb_header, load_buffers, read_uri};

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
        gltf::Gltf::from_slice_without_validation(bytes).map_err(|e| fail(e.to_string()))?;
    let json = document.into_json();
    check_attribute_indices(&json).map_err(fail)?;
    let document = gltf::Document::from_json(json).map_err(|e| fail(e.to_string()))?;
    let base = path.parent().unwrap_or_else(|| Path::new("."));
    let buffers = load_buffers(&document, base, blob).map_err(fail)?;
    let mut warnings = Vec::new();
    let rig = read_rig(&document, &buffers, &mut warnings).map_err(fail)?;

    let mut loader = Loader {
        path,
        document: &document,
        base,
        buffers: &buffers,
        images: vec![None; document.images().len()],
        failed_images: vec![false; document.images().len()],
        specular_images: HashMap::new(),
        model: Model {
            name: model_name(path),
            ..Default::default()
        },
        default_material: None,
        rig,
    };
    for w in warnings {
        loader.warn(w);
    }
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
    let mut model = loader.model;
    if let Some(RigSource { rig, .. }) = loader.rig {
        model.rig = Some(Arc::new(draw_at_rest(rig, &mut model)));
    }
    Ok(model)
}

/// Each moving primitive drawn at the rest pose (before [`Model::finalize`] completes its normals
/// and tangents and draws it again), so that validation sees where it is.
fn draw_at_rest(rig: Rig, model: &mut Model) -> Rig {
    let pose = rig.rest_pose();
    let globals = rig.global_transforms(&pose);
    for (i, p) in model.primitives.iter_mut().enumerate() {
        if matches!(rig.primitives.get(i), Some(Some(_))) {
            p.vertices = rig.deform_with(i, &pose, &globals);
        }
    }
    rig
}

fn model_name(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "model".into())
}

/// gltf-json's own validation looks up each primitive's POSITION accessor before it has checked
/// that the index exists, and panics on one that does not; check first.
fn check_attribute_indices(json: &gltf::json::Root) -> Result<(), String> {
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            for (semantic, index) in &prim.attributes {
                let semantic = match semantic {
                    gltf::json::validation::Checked::Valid(s) => format!("{s:?}"),
                    gltf::json::validation::Checked::Invalid => "(unknown)".into(),
                };
                if index.value() >= json.accessors.len() {
                    return Err(format!(
                        "meshes[{m}].primitives[{p}]: attribute {semantic} refers to accessor \
                         {}, but there are {}",
                        index.value(),
                        json.accessors.len()
                    ));
                }
            }
        }
    }
    Ok(())
}

/// Node trees deeper than this are cyclic or hostile (glTF forbids cycles; the gltf crate does not
/// check).
const MAX_NODE_DEPTH: usize = 256;

struct Loader<'a> {
    path: &'a Path,
    document: &'a gltf::Document,
    base: &'a Path,
    buffers: &'a [gltf::buffer::Data],
    /// Decoded images by glTF image index, shared by every material that uses them.
    images: Vec<Option<Arc<Texture>>>,
    /// Images already reported unusable (warned once, not read again).
    failed_images: Vec<bool>,
    /// KHR_materials_specular stores its strength in alpha; moved to R = G = B for our slot.
    /// Keyed by (image, specularFactor bits): the factor is baked into the map.
    specular_images: HashMap<(usize, u32), Arc<Texture>>,
    model: Model,
    default_material: Option<usize>,
    /// The rig being built, where the file has skins, morph targets or animations.
    rig: Option<RigSource>,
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
        if index >= self.images.len() {
            return None;
        }
        if let Some(t) = &self.images[index] {
            return Some(t.clone());
        }
        if self.failed_images[index] {
            return None;
        }
        let json = &self.document.as_json().images[index];
        let name = image
            .name()
            .map(printable_name)
            .or_else(|| {
                json.uri
                    .as_deref()
                    .filter(|uri| !uri.starts_with("data:"))
                    .map(printable_name)
            })
            .unwrap_or_else(|| format!("image#{index}"));
        match self
            .image_bytes(json)
            .and_then(|bytes| decode_image(&bytes, name.clone()))
        {
            Ok(t) => {
                let t = Arc::new(t);
                self.images[index] = Some(t.clone());
                Some(t)
            }
            Err(e) => {
                self.failed_images[index] = true;
                self.warn(format!(
                    "image '{name}' cannot be used ({e}); a neutral texture is used instead"
                ));
                None
            }
        }
    }

    /// The encoded bytes of an image: a buffer view or a URI. Read from the JSON, because
    /// `gltf::Image::source` panics on an image with a bufferView but no mimeType.
    fn image_bytes(&self, json: &gltf::json::Image) -> Result<Vec<u8>, String> {
        if let Some(view) = json.buffer_view {
            let view = self
                .document
                .as_json()
                .buffer_views
                .get(view.value())
                .ok_or("its bufferView does not exist")?;
            let data = self
                .buffers
                .get(view.buffer.value())
                .ok_or("its buffer does not exist")?;
            let start = view.byte_offset.map_or(0, |o| o.0) as usize;
            let end = start.checked_add(view.byte_length.0 as usize);
            return end
                .and_then(|end| data.0.get(start..end))
                .map(<[u8]>::to_vec)
                .ok_or_else(|| "its bufferView reaches past the end of its buffer".into());
        }
        match &json.uri {
            Some(uri) => read_uri(self.base, uri),
            None => Err("it has neither a uri nor a bufferView".into()),
        }
    }

    fn material(&mut self, m: &gltf::Material) -> Material {
        let pbr = m.pbr_metallic_roughness();
        let name = m
            .name()
            .map(printable_name)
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
        let (declared_skin, declared_profile) = self.dermis_extras(&name, m.extras());
        let alpha = match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask {
                cutoff: m.alpha_cutoff().unwrap_or(0.5),
            },
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        };
        let occlusion = m.occlusion_texture();
        Material {
            base_color: pbr.base_color_factor(),
            albedo: base_color.and_then(|i| self.image(i.texture())),
            normal: m.normal_texture().and_then(|i| self.image(i.texture())),
            specular,
            roughness: (r < 0.999).then(|| (r * r).clamp(0.08, 1.0)),
            declared_skin,
            declared_profile,
            metallic: pbr.metallic_factor().clamp(0.0, 1.0),
            perceptual_roughness: r.clamp(0.0, 1.0),
            metallic_roughness: pbr
                .metallic_roughness_texture()
                .and_then(|i| self.image(i.texture())),
            occlusion_strength: occlusion
                .as_ref()
                .map_or(1.0, |o| o.strength().clamp(0.0, 1.0)),
            occlusion: occlusion.and_then(|i| self.image(i.texture())),
            emissive: m.emissive_factor(),
            emissive_map: m.emissive_texture().and_then(|i| self.image(i.texture())),
            alpha,
            double_sided: m.double_sided(),
            name,
            ..Material::default()
        }
    }

    /// `extras: {"dermis": {"skin": bool, "profile": "NAME"}}` of a material; anything else in
    /// `dermis` is warned about, other extras are left alone.
    fn dermis_extras(
        &mut self,
        material: &str,
        extras: &gltf::json::Extras,
    ) -> (Option<bool>, Option<String>) {
        let Some(raw) = extras else {
            return (None, None);
        };
        let Ok(value) = serde_json::from_str::<serde_json::Value>(raw.get()) else {
            return (None, None);
        };
        let Some(dermis) = value.get("dermis") else {
            return (None, None);
        };
        let Some(fields) = dermis.as_object() else {
            self.warn(format!(
                "material '{material}': extras.dermis is not an object; ignored"
            ));
            return (None, None);
        };
        let mut skin = None;
        let mut profile = None;
        for (key, v) in fields {
            match (key.as_str(), v) {
                ("skin", serde_json::Value::Bool(b)) => skin = Some(*b),
                ("profile", serde_json::Value::String(p)) => profile = Some(p.clone()),
                _ => self.warn(format!(
                    "material '{material}': extras.dermis.{key} = {v} is not understood (skin takes true or false, profile a name); ignored"
                )),
            }
        }
        (skin, profile)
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
                let name = printable_name(&format!("{mesh_name}/{}@{node_name}", prim.index()));
                self.primitive(&prim, node, name, world)?;
            }
        }
        for child in node.children() {
            self.node(&child, world, depth + 1)?;
        }
        Ok(())
    }

    fn primitive(
        &mut self,
        prim: &gltf::Primitive,
        node: &gltf::Node,
        name: String,
        world: Mat4,
    ) -> Result<(), LoadError> {
        use gltf::mesh::{Mode, Semantic};
        let buffers = self.buffers;
        // The reader trusts every accessor (type, stride, bounds) and panics or silently reads
        // nothing where one lies; each is checked first.
        let invalid = |what: &str, problem: String| LoadError::Gltf {
            path: self.path.into(),
            message: format!("primitive '{name}': {what} {problem}"),
        };
        if let Some(a) = prim.get(&Semantic::Positions)
            && let Some(problem) = accessor_problem(&a, POSITION_KINDS, buffers)
        {
            return Err(invalid("POSITION", problem));
        }
        if let Some(a) = prim.indices()
            && let Some(problem) = accessor_problem(&a, INDEX_KINDS, buffers)
        {
            return Err(invalid("the indices", problem));
        }
        let usable =
            |semantic: Semantic, kinds: &[Kind], loader: &mut Self| match prim.get(&semantic) {
                Some(a) => match accessor_problem(&a, kinds, buffers) {
                    Some(problem) => {
                        loader.warn(format!(
                            "primitive '{name}': {semantic:?} {problem}; ignored"
                        ));
                        false
                    }
                    None => true,
                },
                None => false,
            };
        let normals_ok = usable(Semantic::Normals, NORMAL_KINDS, self);
        let tangents_ok = usable(Semantic::Tangents, TANGENT_KINDS, self);
        let uvs_ok = usable(Semantic::TexCoords(0), TEXCOORD_KINDS, self);
        let reader = prim.reader(|b| buffers.get(b.index()).map(|d| &d.0[..]));
        let Some(positions) = reader.read_positions() else {
            self.warn(format!("primitive '{name}' has no POSITION; skipped"));
            return Ok(());
        };
        let mut vertices: Vec<Vertex> = positions
            .map(|p| Vertex {
                position: p,
                ..Default::default()
            })
            .collect();
        let n = vertices.len();

        // An unusable accessor is not read at all: the reader panics on an unexpected type.
        let normals: Option<Vec<[f32; 3]>> = normals_ok
            .then(|| reader.read_normals())
            .flatten()
            .map(Iterator::collect);
        let mut has_normals = normals.as_ref().is_some_and(|v| v.len() == n);
        if let (true, Some(normals)) = (has_normals, &normals) {
            for (v, &nrm) in vertices.iter_mut().zip(normals) {
                v.normal = nrm;
            }
        }
        let tangents: Option<Vec<[f32; 4]>> = tangents_ok
            .then(|| reader.read_tangents())
            .flatten()
            .map(Iterator::collect);
        let mut has_tangents = has_normals && tangents.as_ref().is_some_and(|v| v.len() == n);
        if let (true, Some(tangents)) = (has_tangents, &tangents) {
            for (v, &t) in vertices.iter_mut().zip(tangents) {
                v.tangent = t;
            }
        }
        let uvs: Option<Vec<[f32; 2]>> = uvs_ok
            .then(|| reader.read_tex_coords(0))
            .flatten()
            .map(|t| t.into_f32().collect());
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
                return Ok(());
            }
        };

        let moves = self.rig.as_ref().is_some_and(|r| {
            is_skinned(prim, node)
                || prim.morph_targets().len() > 0
                || r.moving.get(node.index()).copied().unwrap_or(false)
        });
        if moves {
            let material = self.material_index(&prim.material());
            return self.moving_primitive(
                prim,
                node,
                Primitive {
                    name,
                    vertices,
                    indices,
                    material,
                    has_uv,
                    has_normals,
                    has_tangents,
                },
                normals.is_some(),
                tangents.is_some(),
                world,
            );
        }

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
        if let Some(r) = &mut self.rig {
            r.rig.primitives.push(None);
        }
        Ok(())
    }

    /// A primitive that moves: its vertices stay mesh-local (they become the rest shape), its
    /// morph targets and skin influences are read beside them.
    fn moving_primitive(
        &mut self,
        prim: &gltf::Primitive,
        node: &gltf::Node,
        mut p: Primitive,
        file_normals: bool,
        file_tangents: bool,
        world: Mat4,
    ) -> Result<(), LoadError> {
        let usable = |v: Vec3| v.is_finite() && v.length_squared() > 0.0;
        if p.has_normals && !p.vertices.iter().all(|v| usable(Vec3::from(v.normal))) {
            p.has_normals = false;
            self.warn(format!(
                "primitive '{}': unusable NORMALs; recomputed on its rest shape",
                p.name
            ));
        }
        if p.has_tangents
            && !p
                .vertices
                .iter()
                .all(|v| usable(Vec4::from(v.tangent).truncate()) && v.tangent[3].is_finite())
        {
            p.has_tangents = false;
            self.warn(format!(
                "primitive '{}': unusable TANGENTs; regenerated",
                p.name
            ));
        }
        if file_tangents && !file_normals {
            p.has_tangents = false;
        }
        if !p.has_normals {
            p.has_tangents = false;
        }
        let rig = &self.rig.as_ref().expect("a moving primitive has a rig").rig;
        let mut warnings = Vec::new();
        let parts = read_primitive_rig(
            prim,
            node,
            p.vertices.len(),
            rig,
            self.buffers,
            &p.name,
            &mut |w| warnings.push(w),
        )
        .map_err(|message| LoadError::Gltf {
            path: self.path.into(),
            message,
        })?;
        for w in warnings {
            self.warn(w);
        }
        // Mirrored by its node at rest: the winding turns, as on the static path.
        if parts.skin.is_none() && Mat3::from_mat4(world).determinant() < 0.0 {
            for tri in p.indices.chunks_exact_mut(3) {
                tri.swap(1, 2);
            }
        }
        let deformable = Deformable {
            node: node.index(),
            skin: parts.skin,
            rest: p.vertices.clone(),
            targets: parts.targets,
            influences: parts.influences,
        };
        self.model.primitives.push(p);
        if let Some(r) = &mut self.rig {
            r.rig.primitives.push(Some(deformable));
        }
        Ok(())
    }
}

pub(crate) type Kind = (gltf::accessor::DataType, gltf::accessor::Dimensions);
const POSITION_KINDS: &[Kind] = &[(DataType::F32, Dimensions::Vec3)];
const NORMAL_KINDS: &[Kind] = &[(DataType::F32, Dimensions::Vec3)];
const TANGENT_KINDS: &[Kind] = &[(DataType::F32, Dimensions::Vec4)];
const TEXCOORD_KINDS: &[Kind] = &[
    (DataType::F32, Dimensions::Vec2),
    (DataType::U8, Dimensions::Vec2),
    (DataType::U16, Dimensions::Vec2),
];
const INDEX_KINDS: &[Kind] = &[
    (DataType::U8, Dimensions::Scalar),
    (DataType::U16, Dimensions::Scalar),
    (DataType::U32, Dimensions::Scalar),
];
use gltf::accessor::{DataType, Dimensions};

/// What is wrong with an accessor for a use that takes `kinds`, if anything: the wrong component
/// type or shape (glTF 2.0 §3.7.2.1), no elements, or elements (dense or sparse) reaching past
/// their buffer view or buffer. The gltf crate checks none of this before reading.
pub(crate) fn accessor_problem(
    a: &gltf::Accessor,
    kinds: &[Kind],
    buffers: &[gltf::buffer::Data],
) -> Option<String> {
    let index = a.index();
    let kind = (a.data_type(), a.dimensions());
    if !kinds.contains(&kind) {
        let allowed: Vec<String> = kinds.iter().map(|(t, d)| format!("{t:?} {d:?}")).collect();
        return Some(format!(
            "(accessor {index}) holds {:?} {:?}; it must be {}",
            kind.0,
            kind.1,
            allowed.join(" or ")
        ));
    }
    if a.count() == 0 {
        return Some(format!("(accessor {index}) has no elements (count 0)"));
    }
    let size = a.size();
    let span = |view: gltf::buffer::View, offset: usize, count: usize, size: usize, what: &str| {
        let stride = view.stride().unwrap_or(size);
        if stride < size {
            return Some(format!(
                "(accessor {index}) {what}: byteStride {stride} is less than one element ({size} \
                 bytes)"
            ));
        }
        let end = (count - 1)
            .checked_mul(stride)
            .and_then(|b| b.checked_add(offset))
            .and_then(|b| b.checked_add(size));
        let view_end = view.offset().checked_add(view.length());
        let buffer_len = buffers.get(view.buffer().index()).map_or(0, |b| b.0.len());
        match (end, view_end) {
            (Some(end), Some(view_end)) if end <= view.length() && view_end <= buffer_len => None,
            _ => Some(format!(
                "(accessor {index}) {what}: {count} elements from byte {offset} reach past the end \
                 of buffer view {} ({} bytes)",
                view.index(),
                view.length()
            )),
        }
    };
    if let Some(view) = a.view()
        && let Some(problem) = span(view, a.offset(), a.count(), size, "data")
    {
        return Some(problem);
    }
    if let Some(sparse) = a.sparse() {
        let n = sparse.count();
        if n == 0 || n > a.count() {
            return Some(format!(
                "(accessor {index}) has {n} sparse values for {} elements",
                a.count()
            ));
        }
        let indices = sparse.indices();
        let values = sparse.values();
        return span(
            indices.view(),
            indices.offset(),
            n,
            indices.index_type().size(),
            "sparse indices",
        )
        .or_else(|| span(values.view(), values.offset(), n, size, "sparse values"));
    }
    None
}
