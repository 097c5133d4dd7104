//! The model on the GPU: one vertex and index buffer for all primitives, and one material bind
//! group per material (textures, sampler, and a small uniform).

use crate::gpu::GpuContext;
use crate::scene::mesh::{Model, Texture, Vertex};
use wgpu::util::DeviceExt;

/// A material as the shaders read it.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MaterialUniform {
    /// Linear RGBA factor, multiplied into the albedo map.
    pub base_color: [f32; 4],
    /// x: albedo map, y: normal map, z: specular map present (1/0), w: specular scale.
    pub maps: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<MaterialUniform>() == 32);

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
    /// False for a primitive without UVs: drawn without scattering, left out of the atlas.
    pub in_atlas: bool,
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
    let depth_stencil = match depth {
        DepthMode::None => None,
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
        // Loaded meshes do not all wind consistently: draw both faces (passes flip normals behind).
        primitive: wgpu::PrimitiveState {
            cull_mode: None,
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
    let tex = |binding| wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::FRAGMENT,
        ty: wgpu::BindingType::Texture {
            sample_type: wgpu::TextureSampleType::Float { filterable: true },
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    };
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("material"),
        entries: &[
            wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            },
            tex(1),
            tex(2),
            tex(3),
            wgpu::BindGroupLayoutEntry {
                binding: 4,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                count: None,
            },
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

impl GpuMesh {
    /// Uploads `model`: vertices, indices, materials with their textures (mip-mapped).
    pub fn new(ctx: &GpuContext, model: &Model) -> Self {
        let device = &ctx.device;
        let mut vertices: Vec<Vertex> = Vec::new();
        let mut indices: Vec<u32> = Vec::new();
        let mut draws = Vec::new();
        for p in &model.primitives {
            let first_index = indices.len() as u32;
            let base_vertex = vertices.len() as i32;
            vertices.extend_from_slice(&p.vertices);
            indices.extend_from_slice(&p.indices);
            draws.push(Draw {
                first_index,
                index_count: p.indices.len() as u32,
                base_vertex,
                material: p.material.min(model.materials.len().saturating_sub(1)),
                in_atlas: p.has_uv,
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
            usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        });
        let indices_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("indices"),
            contents: bytemuck::cast_slice(&indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        let layout = material_layout(device);
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("material"),
            address_mode_u: wgpu::AddressMode::Repeat,
            address_mode_v: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            anisotropy_clamp: 8,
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
        let materials = mats
            .iter()
            .map(|m| {
                let albedo =
                    upload_texture(ctx, m.albedo.as_deref().unwrap_or(&white), true, max_dim);
                let normal =
                    upload_texture(ctx, m.normal.as_deref().unwrap_or(&flat), false, max_dim);
                let spec =
                    upload_texture(ctx, m.specular.as_deref().unwrap_or(&white), false, max_dim);
                let uniform = MaterialUniform {
                    base_color: m.base_color,
                    maps: [
                        m.albedo.is_some() as u32 as f32,
                        m.normal.is_some() as u32 as f32,
                        m.specular.is_some() as u32 as f32,
                        m.specular
                            .as_deref()
                            .map(|t| 1.0 / mean_red(t))
                            .unwrap_or(1.0),
                    ],
                };
                let buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("material uniform"),
                    contents: bytemuck::bytes_of(&uniform),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                let view = |t: &wgpu::Texture| t.create_view(&Default::default());
                device.create_bind_group(&wgpu::BindGroupDescriptor {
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
                    ],
                })
            })
            .collect();
        Self {
            vertices: vertices_buf,
            occlusion,
            vertex_count: vertices.len(),
            indices: indices_buf,
            draws,
            materials,
            material_layout: layout,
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

    /// Positions only (shadow maps): no material.
    pub fn draw_geometry(&self, pass: &mut wgpu::RenderPass<'_>) {
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_vertex_buffer(1, self.occlusion.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        for d in &self.draws {
            pass.draw_indexed(
                d.first_index..d.first_index + d.index_count,
                d.base_vertex,
                0..1,
            );
        }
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
