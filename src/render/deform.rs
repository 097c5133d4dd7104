//! Skinning and morphing in compute (deform.wgsl): the drawn vertex buffer rewritten from the
//! bind shapes every frame the pose changes, so that the atlas, the stretch maps and the shadows
//! that follow are made from the moving mesh.

use super::gpu_mesh::GpuMesh;
use crate::gpu::GpuContext;
use crate::gpu::timing::PassTimer;
use crate::scene::animation::{Pose, Rig};
use crate::scene::mesh::{Model, Vertex};
use glam::{Mat3, Mat4};
use std::sync::Arc;
use wgpu::util::DeviceExt;

/// The WGSL of this pass.
pub const SHADER: &str = include_str!("deform.wgsl");

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    vertices: [u32; 4],
    morphs: [u32; 4],
}

/// A joint matrix and the inverse transpose of its 3×3.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Joint {
    m: [f32; 16],
    n: [[f32; 4]; 3],
}
const _: () = assert!(std::mem::size_of::<Joint>() == 112);

impl Joint {
    fn new(m: Mat4) -> Self {
        let l = Mat3::from_mat4(m);
        let det = l.determinant();
        let n = if det.abs() > f32::MIN_POSITIVE {
            l.inverse().transpose()
        } else {
            l
        };
        Self {
            m: m.to_cols_array(),
            n: [
                n.x_axis.extend(0.0).to_array(),
                n.y_axis.extend(0.0).to_array(),
                n.z_axis.extend(0.0).to_array(),
            ],
        }
    }
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Influence {
    joints: [u32; 8],
    weights: [f32; 8],
}

/// One moving primitive: where its vertices, matrices and weights lie in the pass's buffers.
struct Moving {
    primitive: usize,
    node: usize,
    skin: Option<usize>,
    first_joint: usize,
    first_weight: usize,
    targets: usize,
    params_offset: u32,
    vertex_count: u32,
}

/// Skinning and morphing on the GPU (compute): the rest mesh, its morph deltas and joint
/// influences in storage buffers, the drawn vertex buffer written from them for each new pose.
pub struct DeformPass {
    rig: Arc<Rig>,
    moving: Vec<Moving>,
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    joints: wgpu::Buffer,
    joint_count: usize,
    weights: wgpu::Buffer,
    weight_count: usize,
}

const PARAMS_STRIDE: u32 = 256;

impl DeformPass {
    /// The pass for `model`'s moving primitives, or `None` if nothing in it moves.
    pub fn new(ctx: &GpuContext, model: &Model, mesh: &GpuMesh) -> Option<Self> {
        let rig = model.rig.clone()?;
        let device = &ctx.device;
        let total: usize = model.primitives.iter().map(|p| p.vertices.len()).sum();
        let mut rest: Vec<Vertex> = Vec::with_capacity(total);
        let mut influences: Vec<Influence> = Vec::new();
        let mut deltas: Vec<[f32; 4]> = Vec::new();
        let mut params: Vec<Params> = Vec::new();
        let mut moving = Vec::new();
        let (mut joint_count, mut weight_count) = (0usize, 0usize);
        for (i, p) in model.primitives.iter().enumerate() {
            let deformable = rig.primitives.get(i).and_then(|d| d.as_ref());
            let Some(d) = deformable.filter(|d| d.rest.len() == p.vertices.len()) else {
                rest.extend_from_slice(&p.vertices);
                continue;
            };
            let first_vertex = rest.len() as u32;
            debug_assert_eq!(first_vertex as i32, mesh.draws[i].base_vertex);
            rest.extend_from_slice(&d.rest);
            let count = d.rest.len();
            let first_delta = deltas.len() as u32;
            for t in &d.targets {
                for v in 0..count {
                    let get = |a: &Vec<[f32; 3]>| {
                        let x = a.get(v).copied().unwrap_or([0.0; 3]);
                        [x[0], x[1], x[2], 0.0]
                    };
                    deltas.push(get(&t.position));
                    deltas.push(get(&t.normal));
                    deltas.push(get(&t.tangent));
                }
            }
            let skinned = d.skin.is_some() && d.influences.len() == count;
            let first_influence = influences.len() as u32;
            if skinned {
                influences.extend(d.influences.iter().map(|inf| Influence {
                    joints: inf.joints,
                    weights: inf.weights,
                }));
            }
            let joints = match d.skin {
                Some(s) if skinned => rig.skins[s].joints.len(),
                _ => 1,
            };
            params.push(Params {
                vertices: [
                    first_vertex,
                    count as u32,
                    joint_count as u32,
                    skinned as u32,
                ],
                morphs: [
                    first_delta,
                    d.targets.len() as u32,
                    weight_count as u32,
                    first_influence,
                ],
            });
            moving.push(Moving {
                primitive: i,
                node: d.node,
                skin: d.skin.filter(|_| skinned),
                first_joint: joint_count,
                first_weight: weight_count,
                targets: d.targets.len(),
                params_offset: (params.len() as u32 - 1) * PARAMS_STRIDE,
                vertex_count: count as u32,
            });
            joint_count += joints;
            weight_count += d.targets.len();
        }
        if moving.is_empty() {
            return None;
        }
        let storage = |label: &str, bytes: &[u8], extra: wgpu::BufferUsages| {
            // Empty bindings are not allowed: one joint's worth of zeros (112 bytes) stands in.
            let contents: &[u8] = if bytes.is_empty() { &[0u8; 112] } else { bytes };
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::STORAGE | extra,
            })
        };
        let rest_buf = storage(
            "deform rest",
            bytemuck::cast_slice(&rest),
            wgpu::BufferUsages::empty(),
        );
        let influences_buf = storage(
            "deform influences",
            bytemuck::cast_slice(&influences),
            wgpu::BufferUsages::empty(),
        );
        let deltas_buf = storage(
            "deform deltas",
            bytemuck::cast_slice(&deltas),
            wgpu::BufferUsages::empty(),
        );
        let weights = storage(
            "morph weights",
            &vec![0u8; weight_count.max(1) * 4],
            wgpu::BufferUsages::COPY_DST,
        );
        let joints = storage(
            "joint matrices",
            &vec![0u8; joint_count.max(1) * std::mem::size_of::<Joint>()],
            wgpu::BufferUsages::COPY_DST,
        );
        let mut params_bytes = vec![0u8; params.len() * PARAMS_STRIDE as usize];
        for (k, p) in params.iter().enumerate() {
            let o = k * PARAMS_STRIDE as usize;
            params_bytes[o..o + 32].copy_from_slice(bytemuck::bytes_of(p));
        }
        let params_buf = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("deform params"),
            contents: &params_bytes,
            usage: wgpu::BufferUsages::UNIFORM,
        });
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("deform"),
            source: wgpu::ShaderSource::Wgsl(SHADER.into()),
        });
        let compute = wgpu::ShaderStages::COMPUTE;
        let buffer = |binding, ty, dynamic| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: compute,
            ty: wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: dynamic,
                min_binding_size: None,
            },
            count: None,
        };
        let read = wgpu::BufferBindingType::Storage { read_only: true };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("deform"),
            entries: &[
                buffer(0, wgpu::BufferBindingType::Uniform, true),
                buffer(1, read, false),
                buffer(2, read, false),
                buffer(3, read, false),
                buffer(4, read, false),
                buffer(5, read, false),
                buffer(
                    6,
                    wgpu::BufferBindingType::Storage { read_only: false },
                    false,
                ),
            ],
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("deform"),
            layout: &layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &params_buf,
                        offset: 0,
                        size: wgpu::BufferSize::new(32),
                    }),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: rest_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 2,
                    resource: influences_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 3,
                    resource: deltas_buf.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: weights.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: joints.as_entire_binding(),
                },
                wgpu::BindGroupEntry {
                    binding: 6,
                    resource: mesh.vertices.as_entire_binding(),
                },
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("deform"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("deform"),
            layout: Some(&pipeline_layout),
            module: &shader,
            entry_point: Some("main"),
            compilation_options: Default::default(),
            cache: None,
        });
        Some(Self {
            rig,
            moving,
            pipeline,
            bind_group,
            joints,
            joint_count,
            weights,
            weight_count,
        })
    }

    /// The model's skins, morph targets and clips.
    pub fn rig(&self) -> &Rig {
        &self.rig
    }

    /// Upload the joint matrices and morph weights of `pose` (recorded by the next [`record`]).
    ///
    /// [`record`]: DeformPass::record
    pub fn set_pose(&self, queue: &wgpu::Queue, pose: &Pose) {
        let globals = self.rig.global_transforms(pose);
        let mut joints = vec![Joint::new(Mat4::IDENTITY); self.joint_count.max(1)];
        let mut weights = vec![0.0f32; self.weight_count.max(1)];
        for m in &self.moving {
            let matrices = self.rig.joint_matrices(m.primitive, &globals);
            // A skin's matrices, or the node's one where the primitive is drawn unskinned.
            let count = if m.skin.is_some() { matrices.len() } else { 1 };
            for (k, &matrix) in matrices.iter().take(count).enumerate() {
                joints[m.first_joint + k] = Joint::new(matrix);
            }
            if m.skin.is_none() && matrices.len() > 1 {
                // Skinned in the file but its influences unusable: its node's transform.
                joints[m.first_joint] = Joint::new(globals[m.node]);
            }
            let w = self.rig.morph_weights(m.primitive, pose);
            for k in 0..m.targets {
                weights[m.first_weight + k] = w.get(k).copied().unwrap_or(0.0);
            }
        }
        queue.write_buffer(&self.joints, 0, bytemuck::cast_slice(&joints));
        queue.write_buffer(&self.weights, 0, bytemuck::cast_slice(&weights));
    }

    /// Rewrite the moving primitives' drawn vertices from the uploaded pose.
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, timer: &mut PassTimer) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("deform"),
            timestamp_writes: timer.compute_writes("deform"),
        });
        pass.set_pipeline(&self.pipeline);
        for m in &self.moving {
            pass.set_bind_group(0, &self.bind_group, &[m.params_offset]);
            pass.dispatch_workgroups(m.vertex_count.div_ceil(64), 1, 1);
        }
    }

    /// The primitives (model order) that this pass moves.
    pub fn moving_primitives(&self) -> impl Iterator<Item = usize> + '_ {
        self.moving.iter().map(|m| m.primitive)
    }
}
