//! The model on the GPU: one vertex and index buffer for all primitives, and one material bind
//! group per material (textures, sampler, and a small uniform).

use crate::gpu::GpuContext;
use crate::gpu::resources::{sampler_entry, texture_entry, uniform_entry};
use crate::scene::mesh::{AlphaMode, Material, Model, Texture, Vertex};
use crate::skin::profile::Profile;
use wgpu::util::DeviceExt;

/// The material maps' sample type.
const FILTERABLE: wgpu::TextureSampleType = wgpu::TextureSampleType::Float { filterable: true };

/// A material as the shaders read it (composite.wgsl's `Material`).
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialUniform {
    /// Linear RGBA factor, multiplied into the albedo map.
    pub base_color: [f32; 4],
    /// x: albedo map, y: normal map, z: specular map present (1/0), w: specular scale.
    pub maps: [f32; 4],
    /// x: 1 = a standard (metallic-roughness) surface, 0 = skin; y: perceptual roughness (standard);
    /// z: metallic; w: alpha: > 0 the mask's cutoff, 0 opaque, −1 blended.
    pub shading: [f32; 4],
    /// x: metallic-roughness map, y: occlusion map, z: emissive map present (1/0); w: occlusion
    /// strength.
    pub maps2: [f32; 4],
    /// rgb: emissive factor; a: 1 = a profile map.
    pub emissive: [f32; 4],
    /// x: the skin's Beckmann roughness (0: the renderer's setting); y: the glTF roughness factor
    /// the roughness map is multiplied by; z: 1 = drawn from the front only (back culled).
    pub skin: [f32; 4],
    /// The material's weight of each of the frame's profiles (one of them 1 for a material with
    /// one profile).
    pub profile_weights: [[f32; 4]; 2],
    /// The frame's profile behind each channel of the profile map (r, g, b, a; ≥ 8: none).
    pub map_profiles: [u32; 4],
}
const _: () = assert!(std::mem::size_of::<MaterialUniform>() == 144);

/// One draw: a range of the index buffer with its material.
#[derive(Clone, Debug)]
pub struct Draw {
    /// First index of the draw in the index buffer.
    pub first_index: u32,
    /// Number of indices.
    pub index_count: u32,
    /// Added to every index.
    pub base_vertex: i32,
    /// Index into `materials`.
    pub material: usize,
    /// False for a primitive without UVs or with a non-skin material: drawn without scattering,
    /// left out of the atlas.
    pub in_atlas: bool,
    /// How the draw's material uses alpha, and whether its back faces are culled.
    pub pass: DrawPass,
    /// The centre of the primitive's bounds, model units (blended draws are sorted by it).
    pub center: [f32; 3],
}

/// Which pipelines draw a primitive.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrawPass {
    /// Opaque, both faces.
    Opaque,
    /// Opaque, front faces only (a standard material that is not double-sided).
    OpaqueCulled,
    /// Alpha-masked: the depth pre-pass and the shadows discard below the cutoff.
    Masked,
    /// Alpha-blended: drawn after every opaque surface and after the scattering, far to near.
    Blended,
}

/// A model on the GPU: one vertex and index buffer for all primitives, a bind group per material.
pub struct GpuMesh {
    /// The drawn vertices (rest pose, or the last pose the deform pass wrote).
    pub vertices: wgpu::Buffer,
    /// Per vertex, the share of the sky it sees (ambient occlusion, [`crate::ibl::occlusion`]):
    /// a second vertex buffer (location 5), 1 until [`GpuMesh::set_occlusion`].
    pub occlusion: wgpu::Buffer,
    vertex_count: usize,
    /// All primitives' indices (u32).
    pub indices: wgpu::Buffer,
    /// One draw per primitive.
    pub draws: Vec<Draw>,
    /// One bind group per material (uniform, albedo, normal and specular maps, sampler).
    pub materials: Vec<wgpu::BindGroup>,
    /// The layout of the material bind groups (group 1 of the mesh passes).
    pub material_layout: wgpu::BindGroupLayout,
    /// Per material, what an alpha mask reads (the uniform, the albedo map, the sampler: group 1
    /// of the compute rasteriser, which binds it at every draw's dispatch; the other six maps
    /// would cost wgpu's tracking there and are not read).
    pub masks: Vec<wgpu::BindGroup>,
    /// The layout of [`Self::masks`] (shadow.wgsl's group 1).
    pub mask_layout: wgpu::BindGroupLayout,
}

/// The vertex layout: position, normal, tangent, UV, atlas UV (locations 0 to 4).
pub const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 5] = wgpu::vertex_attr_array![
    0 => Float32x3, 1 => Float32x3, 2 => Float32x4, 3 => Float32x2, 4 => Float32x2
];

/// The occlusion buffer's layout (location 5).
pub const OCCLUSION_ATTRIBUTES: [wgpu::VertexAttribute; 1] = wgpu::vertex_attr_array![5 => Float32];

/// The vertex buffer layout of [`VERTEX_ATTRIBUTES`].
pub fn vertex_layout() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: std::mem::size_of::<Vertex>() as u64,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &VERTEX_ATTRIBUTES,
    }
}

/// The occlusion buffer's layout: one f32 per vertex at location 5.
pub fn occlusion_layout() -> wgpu::VertexBufferLayout<'static> {
    wgpu::VertexBufferLayout {
        array_stride: 4,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes: &OCCLUSION_ATTRIBUTES,
    }
}

/// How a mesh pass tests and writes depth: `Write` a fresh depth (compare Less), or shade only
/// where an earlier pass left the same depth (`Equal`, no write); `None` for no depth at all.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DepthMode {
    /// No depth attachment.
    None,
    /// Test `Less` and write.
    Write {
        /// The depth format.
        format: wgpu::TextureFormat,
        /// Depth bias (slope-scaled for shadow maps).
        bias: wgpu::DepthBiasState,
    },
    /// Test `Less`, no write (blended surfaces over what is drawn).
    Test {
        /// The depth format.
        format: wgpu::TextureFormat,
    },
    /// Test `Equal`, no write.
    Equal {
        /// The depth format.
        format: wgpu::TextureFormat,
        /// The bias of the pass that wrote the depth (the same, to match it).
        bias: wgpu::DepthBiasState,
    },
}

/// A pipeline that draws the mesh's vertices (`vs_main` of `shader`), both faces, with the
/// fragment entry `fragment` writing `targets` (no fragment stage when `None`).
pub fn mesh_pipeline(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    fragment: Option<&str>,
    targets: &[Option<wgpu::ColorTargetState>],
    depth: DepthMode,
) -> wgpu::RenderPipeline {
    specialised_mesh_pipeline(device, label, layout, shader, fragment, &[], targets, depth)
}

/// [`mesh_pipeline`] with values for the fragment stage's pipeline-overridable constants.
#[allow(clippy::too_many_arguments)]
pub fn specialised_mesh_pipeline(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    fragment: Option<&str>,
    constants: &[(&str, f64)],
    targets: &[Option<wgpu::ColorTargetState>],
    depth: DepthMode,
) -> wgpu::RenderPipeline {
    culled_mesh_pipeline(
        device, label, layout, shader, fragment, constants, targets, depth, None,
    )
}

/// [`specialised_mesh_pipeline`] that culls the faces `cull` (`None`: draws both).
#[allow(clippy::too_many_arguments)]
pub fn culled_mesh_pipeline(
    device: &wgpu::Device,
    label: &str,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    fragment: Option<&str>,
    constants: &[(&str, f64)],
    targets: &[Option<wgpu::ColorTargetState>],
    depth: DepthMode,
    cull: Option<wgpu::Face>,
) -> wgpu::RenderPipeline {
    let depth_stencil = match depth {
        DepthMode::None => None,
        DepthMode::Test { format } => Some(wgpu::DepthStencilState {
            format,
            depth_write_enabled: Some(false),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        DepthMode::Write { format, bias } | DepthMode::Equal { format, bias } => {
            let write = matches!(depth, DepthMode::Write { .. });
            Some(wgpu::DepthStencilState {
                format,
                depth_write_enabled: Some(write),
                depth_compare: Some(if write {
                    wgpu::CompareFunction::Less
                } else {
                    wgpu::CompareFunction::Equal
                }),
                stencil: Default::default(),
                bias,
            })
        }
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(label),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &[Some(vertex_layout()), Some(occlusion_layout())],
        },
        // Loaded meshes do not all wind consistently: draw both faces (passes flip normals behind),
        // unless a material says it is one-sided.
        primitive: wgpu::PrimitiveState {
            cull_mode: cull,
            ..Default::default()
        },
        depth_stencil,
        multisample: Default::default(),
        fragment: fragment.map(|entry| wgpu::FragmentState {
            module: shader,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants,
                ..Default::default()
            },
            targets,
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// A colour target written whole, without blending.
pub fn color_target(format: wgpu::TextureFormat) -> Option<wgpu::ColorTargetState> {
    Some(wgpu::ColorTargetState {
        format,
        blend: None,
        write_mask: wgpu::ColorWrites::ALL,
    })
}

/// The material bind group layout.
pub fn material_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    // Compute too: the visibility buffer's shading (visibility.rs) reads the materials.
    let stages = wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE;
    let tex = |binding| texture_entry(binding, stages, FILTERABLE, false);
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("material"),
        entries: &[
            uniform_entry(0, stages | wgpu::ShaderStages::VERTEX),
            tex(1),
            tex(2),
            tex(3),
            sampler_entry(4, stages, wgpu::SamplerBindingType::Filtering),
            tex(5),
            tex(6),
            tex(7),
            tex(8),
        ],
    })
}

/// The layout of [`GpuMesh::masks`]: bindings 0 (the material's uniform), 1 (the albedo map)
/// and 4 (the sampler) of [`material_layout`].
pub fn mask_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    let compute = wgpu::ShaderStages::COMPUTE;
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("material mask"),
        entries: &[
            uniform_entry(0, compute),
            texture_entry(1, compute, FILTERABLE, false),
            sampler_entry(4, compute, wgpu::SamplerBindingType::Filtering),
        ],
    })
}

/// Upload an RGBA8 image with a full mip chain (box-filtered on the CPU).
pub fn upload_texture(ctx: &GpuContext, tex: &Texture, srgb: bool, max_dim: u32) -> wgpu::Texture {
    let mut img = image::RgbaImage::from_raw(tex.width, tex.height, tex.rgba8.clone())
        .unwrap_or_else(|| image::RgbaImage::from_pixel(1, 1, image::Rgba([255, 255, 255, 255])));
    if img.width() > max_dim || img.height() > max_dim {
        let s = max_dim as f32 / img.width().max(img.height()) as f32;
        let (w, h) = (
            ((img.width() as f32 * s) as u32).max(1),
            ((img.height() as f32 * s) as u32).max(1),
        );
        log::warn!(
            "texture {} is {}x{}, over the device limit {max_dim}: downscaled to {w}x{h}",
            tex.name,
            tex.width,
            tex.height
        );
        img = image::imageops::resize(&img, w, h, image::imageops::FilterType::Triangle);
    }
    let mips = 32 - img.width().max(img.height()).leading_zeros();
    let format = if srgb {
        wgpu::TextureFormat::Rgba8UnormSrgb
    } else {
        wgpu::TextureFormat::Rgba8Unorm
    };
    let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(&tex.name),
        size: wgpu::Extent3d {
            width: img.width(),
            height: img.height(),
            depth_or_array_layers: 1,
        },
        mip_level_count: mips,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    let mut level = img;
    for mip in 0..mips {
        ctx.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &texture,
                mip_level: mip,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            level.as_raw(),
            wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(4 * level.width()),
                rows_per_image: Some(level.height()),
            },
            wgpu::Extent3d {
                width: level.width(),
                height: level.height(),
                depth_or_array_layers: 1,
            },
        );
        if mip + 1 < mips {
            let (w, h) = ((level.width() / 2).max(1), (level.height() / 2).max(1));
            // Filtering sRGB bytes directly darkens slightly; acceptable for mips of albedo.
            level = image::imageops::resize(&level, w, h, image::imageops::FilterType::Triangle);
        }
    }
    texture
}

fn solid(name: &str, rgba: [u8; 4]) -> Texture {
    Texture {
        name: name.into(),
        width: 1,
        height: 1,
        rgba8: rgba.to_vec(),
    }
}

/// Mean of the red channel, to normalise a specular-intensity map.
fn mean_red(tex: &Texture) -> f32 {
    let n = (tex.width as usize * tex.height as usize).max(1);
    let sum: u64 = tex.rgba8.chunks_exact(4).map(|p| p[0] as u64).sum();
    (sum as f32 / n as f32 / 255.0).max(1e-3)
}

/// The uniform of material `m`, whose profiles are found in `profiles` (the frame's, profile 0 the
/// renderer's own).
pub fn material_uniform(m: &Material, profiles: &[Profile]) -> MaterialUniform {
    let slot = |p: &Profile| profiles.iter().position(|q| q == p).unwrap_or(0);
    let mut weights = [0.0f32; 8];
    weights[m.profile.as_deref().map_or(0, slot).min(7)] = 1.0;
    let mut map_profiles = [u32::MAX; 4];
    if let Some(map) = &m.profile_map {
        for (dst, p) in map_profiles.iter_mut().zip(&map.profiles) {
            *dst = slot(p) as u32;
        }
    }
    let flag = |b: bool| b as u32 as f32;
    let standard = !m.skin;
    MaterialUniform {
        base_color: m.base_color,
        maps: [
            flag(m.albedo.is_some()),
            flag(m.normal.is_some()),
            flag(m.specular.is_some()),
            m.specular
                .as_deref()
                .map(|t| 1.0 / mean_red(t))
                .unwrap_or(1.0),
        ],
        shading: [
            flag(standard),
            m.perceptual_roughness.clamp(0.0, 1.0),
            m.metallic.clamp(0.0, 1.0),
            match m.alpha {
                AlphaMode::Opaque => 0.0,
                AlphaMode::Mask { cutoff } => cutoff.clamp(1e-4, 1.0),
                AlphaMode::Blend => -1.0,
            },
        ],
        maps2: [
            flag(m.metallic_roughness.is_some()),
            flag(m.occlusion.is_some()),
            flag(m.emissive_map.is_some()),
            m.occlusion_strength.clamp(0.0, 1.0),
        ],
        emissive: [
            m.emissive[0],
            m.emissive[1],
            m.emissive[2],
            flag(m.profile_map.is_some()),
        ],
        skin: [
            m.roughness.unwrap_or(0.0).clamp(0.0, 1.0),
            m.perceptual_roughness.clamp(0.0, 1.0),
            flag(standard && !m.double_sided),
            0.0,
        ],
        profile_weights: [
            [weights[0], weights[1], weights[2], weights[3]],
            [weights[4], weights[5], weights[6], weights[7]],
        ],
        map_profiles,
    }
}

/// How a draw of material `m` is drawn.
pub fn draw_pass(m: &Material) -> DrawPass {
    match m.alpha {
        AlphaMode::Blend => DrawPass::Blended,
        AlphaMode::Mask { .. } => DrawPass::Masked,
        AlphaMode::Opaque if !m.skin && !m.double_sided => DrawPass::OpaqueCulled,
        AlphaMode::Opaque => DrawPass::Opaque,
    }
}

impl GpuMesh {
    /// Uploads `model`: vertices, indices, materials with their textures (mip-mapped, filtered
    /// with up to `anisotropy` samples); `profiles` are the frame's profiles, which the
    /// materials' profile weights index.
    pub fn new(ctx: &GpuContext, model: &Model, profiles: &[Profile], anisotropy: u16) -> Self {
        let device = &ctx.device;
        let mut vertices: Vec<Vertex> = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut draws = Vec::new();
        for p in &model.primitives {
            let first_index = indices.len() as u32;
            let base_vertex = vertices.len() as i32;
            vertices.extend_from_slice(&p.vertices);
            indices.extend_from_slice(&p.indices);
            let material = p.material.min(model.materials.len().saturating_sub(1));
            let (lo, hi) = p.vertices.iter().fold(
                (glam::Vec3::splat(f32::MAX), glam::Vec3::splat(f32::MIN)),
                |(lo, hi), v| {
                    let q = glam::Vec3::from(v.position);
                    (lo.min(q), hi.max(q))
                },
            );
            draws.push(Draw {
                first_index,
                index_count: p.indices.len() as u32,
                base_vertex,
                material,
                in_atlas: model.scatters(p),
                pass: model
                    .materials
                    .get(material)
                    .map_or(DrawPass::Opaque, draw_pass),
                center: ((lo + hi) * 0.5).into(),
            });
        }
        let vertices_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("vertices"),
            contents: bytemuck::cast_slice(&vertices),
            // Storage: the deform pass rewrites it when the model moves; copy: tests read it back.
            usage: wgpu::BufferUsages::VERTEX
                | wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_SRC,
        });
        let occlusion = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("vertex occlusion"),
            contents: bytemuck::cast_slice(&vec![1.0f32; vertices.len().max(1)]),
            // Storage: the visibility buffer's shading reads it per pixel.
            usage: wgpu::BufferUsages::VERTEX
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::STORAGE,
        });
        let indices_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("indices"),
            contents: bytemuck::cast_slice(&indices),
            usage: wgpu::BufferUsages::INDEX | wgpu::BufferUsages::STORAGE,
        });
        let layout = material_layout(device);
        let masks_layout = mask_layout(device);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("material"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            anisotropy_clamp: anisotropy.max(1),
            ..Default::default()
        });
        let max_dim = device.limits().max_texture_dimension_2d;
        let white = solid("white", [255, 255, 255, 255]);
        let flat = solid("flat-normal", [128, 128, 255, 255]);
        let default_material = crate::scene::mesh::Material::default();
        let mats: Vec<&crate::scene::mesh::Material> = if model.materials.is_empty() {
            vec![&default_material]
        } else {
            model.materials.iter().collect()
        };
        let (materials, masks) = mats
            .iter()
            .map(|m| {
                let albedo =
                    upload_texture(ctx, m.albedo.as_deref().unwrap_or(&white), true, max_dim);
                let normal =
                    upload_texture(ctx, m.normal.as_deref().unwrap_or(&flat), false, max_dim);
                let spec =
                    upload_texture(ctx, m.specular.as_deref().unwrap_or(&white), false, max_dim);
                let linear = |t: &Option<std::sync::Arc<Texture>>| {
                    upload_texture(ctx, t.as_deref().unwrap_or(&white), false, max_dim)
                };
                let metallic_roughness = linear(&m.metallic_roughness);
                let occlusion = linear(&m.occlusion);
                let emissive = upload_texture(
                    ctx,
                    m.emissive_map.as_deref().unwrap_or(&white),
                    true,
                    max_dim,
                );
                let profile_map = upload_texture(
                    ctx,
                    m.profile_map.as_ref().map_or(&white, |p| &*p.texture),
                    false,
                    max_dim,
                );
                let uniform = material_uniform(m, profiles);
                let buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("material uniform"),
                    contents: bytemuck::bytes_of(&uniform),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                let view = |t: &wgpu::Texture| t.create_view(&Default::default());
                let mask = crate::gpu::resources::bind_group_at(
                    device,
                    "material mask",
                    &masks_layout,
                    &[
                        (0, buf.as_entire_binding()),
                        (1, wgpu::BindingResource::TextureView(&view(&albedo))),
                        (4, wgpu::BindingResource::Sampler(&sampler)),
                    ],
                );
                let material = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some(&m.name),
                    layout: &layout,
                    entries: &[
                        wgpu::BindGroupEntry {
                            binding: 0,
                            resource: buf.as_entire_binding(),
                        },
                        wgpu::BindGroupEntry {
                            binding: 1,
                            resource: wgpu::BindingResource::TextureView(&view(&albedo)),
                        },
                        wgpu::BindGroupEntry {
                            binding: 2,
                            resource: wgpu::BindingResource::TextureView(&view(&normal)),
                        },
                        wgpu::BindGroupEntry {
                            binding: 3,
                            resource: wgpu::BindingResource::TextureView(&view(&spec)),
                        },
                        wgpu::BindGroupEntry {
                            binding: 4,
                            resource: wgpu::BindingResource::Sampler(&sampler),
                        },
                        wgpu::BindGroupEntry {
                            binding: 5,
                            resource: wgpu::BindingResource::TextureView(&view(
                                &metallic_roughness,
                            )),
                        },
                        wgpu::BindGroupEntry {
                            binding: 6,
                            resource: wgpu::BindingResource::TextureView(&view(&occlusion)),
                        },
                        wgpu::BindGroupEntry {
                            binding: 7,
                            resource: wgpu::BindingResource::TextureView(&view(&emissive)),
                        },
                        wgpu::BindGroupEntry {
                            binding: 8,
                            resource: wgpu::BindingResource::TextureView(&view(&profile_map)),
                        },
                    ],
                });
                (material, mask)
            })
            .unzip();
        Self {
            vertices: vertices_buf,
            occlusion,
            vertex_count: vertices.len(),
            indices: indices_buf,
            draws,
            materials,
            material_layout: layout,
            masks,
            mask_layout: masks_layout,
        }
    }

    /// Sets each vertex's occlusion: per primitive, per vertex, in the model's order (as
    /// [`crate::ibl::occlusion::vertex_occlusion`] gives it); `None` puts back 1 everywhere.
    pub fn set_occlusion(&self, queue: &wgpu::Queue, occlusion: Option<&[Vec<f32>]>) {
        let values: Vec<f32> = match occlusion {
            Some(per_primitive) => per_primitive.iter().flatten().copied().collect(),
            None => vec![1.0; self.vertex_count],
        };
        if values.len() == self.vertex_count && !values.is_empty() {
            queue.write_buffer(&self.occlusion, 0, bytemuck::cast_slice(&values));
        }
    }

    /// Record every draw (optionally only those in the atlas) with its material in group `group`.
    pub fn draw(&self, pass: &mut wgpu::RenderPass<'_>, group: u32, atlas_only: bool) {
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_vertex_buffer(1, self.occlusion.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        for d in &self.draws {
            if atlas_only && !d.in_atlas {
                continue;
            }
            pass.set_bind_group(group, &self.materials[d.material], &[]);
            pass.draw_indexed(
                d.first_index..d.first_index + d.index_count,
                d.base_vertex,
                0..1,
            );
        }
    }

    /// Record the draws for which `keep` holds, in order, with their materials in group `group`.
    pub fn draw_where(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        group: Option<u32>,
        keep: impl Fn(&Draw) -> bool,
    ) {
        self.draw_in_order(
            pass,
            group,
            (0..self.draws.len()).filter(|&i| keep(&self.draws[i])),
        );
    }

    /// Record draws `order` (indices into `draws`), with their materials in group `group`.
    pub fn draw_in_order(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        group: Option<u32>,
        order: impl Iterator<Item = usize>,
    ) {
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_vertex_buffer(1, self.occlusion.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        for d in order.filter_map(|i| self.draws.get(i)) {
            if let Some(group) = group {
                pass.set_bind_group(group, &self.materials[d.material], &[]);
            }
            pass.draw_indexed(
                d.first_index..d.first_index + d.index_count,
                d.base_vertex,
                0..1,
            );
        }
    }

    /// Whether any draw goes through `which`.
    pub fn has(&self, which: DrawPass) -> bool {
        self.draws.iter().any(|d| d.pass == which)
    }
}

/// A depth attachment: cleared to the far plane, or keeping what an earlier pass wrote; kept for
/// later passes or discarded.
pub fn depth_attachment(
    view: &wgpu::TextureView,
    clear: bool,
    store: bool,
) -> wgpu::RenderPassDepthStencilAttachment<'_> {
    wgpu::RenderPassDepthStencilAttachment {
        view,
        depth_ops: Some(wgpu::Operations {
            load: if clear {
                wgpu::LoadOp::Clear(1.0)
            } else {
                wgpu::LoadOp::Load
            },
            store: if store {
                wgpu::StoreOp::Store
            } else {
                wgpu::StoreOp::Discard
            },
        }),
        stencil_ops: None,
    }
}

/// A colour attachment cleared to `color` (for integer formats the components are taken as
/// integers) and stored.
pub fn cleared_color(
    view: &wgpu::TextureView,
    color: wgpu::Color,
) -> Option<wgpu::RenderPassColorAttachment<'_>> {
    Some(wgpu::RenderPassColorAttachment {
        view,
        depth_slice: None,
        resolve_target: None,
        ops: wgpu::Operations {
            load: wgpu::LoadOp::Clear(color),
            store: wgpu::StoreOp::Store,
        },
    })
}

/// A render pass over the mesh's targets.
pub fn begin_mesh_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    label: &str,
    color_attachments: &[Option<wgpu::RenderPassColorAttachment<'_>>],
    depth: wgpu::RenderPassDepthStencilAttachment<'_>,
    timestamp_writes: Option<wgpu::RenderPassTimestampWrites<'_>>,
) -> wgpu::RenderPass<'e> {
    encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some(label),
        color_attachments,
        depth_stencil_attachment: Some(depth),
        timestamp_writes,
        occlusion_query_set: None,
        multiview_mask: None,
    })
}
