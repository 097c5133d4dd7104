//! The frame uniform and the frame bind group that every pass shares (common.wgsl's `Frame`
//! and group 0): the lights (the host's, then the environment's sources), the camera, the
//! environment's harmonics, the profile's Gaussians, and what the lit atlases depend on.

use bytemuck::Zeroable;
use glam::Vec3;

use super::{DebugView, MAX_LIGHTS, MAX_SHADOW_LAYERS, SkinRenderer, environment, shadow};
use crate::scene::camera::CameraView;
use crate::scene::light::{Light, LightKind};

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct LightUniform {
    kind: [f32; 4],
    dir_pos: [f32; 4],
    axis: [f32; 4],
    radiance: [f32; 4],
    view_proj: [f32; 16],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct FrameUniform {
    view_proj: [f32; 16],
    inv_view_proj: [f32; 16],
    model: [f32; 16],
    model_rotation: [f32; 16],
    eye: [f32; 4],
    env_irradiance: [[f32; 4]; 9],
    env_specular_share: [[f32; 4]; 9],
    env: [f32; 4],
    background: [f32; 4],
    params0: [f32; 4],
    params1: [f32; 4],
    flags: [u32; 4],
    gaussians: [[f32; 4]; 8],
    lights: [LightUniform; MAX_LIGHTS],
    lobes: [f32; 4],
    profile_info: [f32; 4],
    profiles: [[[f32; 4]; 8]; 8],
}
const _: () = assert!(
    std::mem::size_of::<FrameUniform>() == 4 * 64 + 24 * 16 + 8 * 16 + 4 * 128 + 2 * 16 + 64 * 16
);

/// What the frame bind group is made of, kept to remake it when the environment changes.
pub(super) struct FrameResources {
    pub(super) shadow_sampler: wgpu::Sampler,
    pub(super) linear: wgpu::Sampler,
    pub(super) env_sampler: wgpu::Sampler,
    pub(super) beckmann: wgpu::TextureView,
    pub(super) rho_dt: wgpu::TextureView,
    /// Placeholders for frames without an environment: its layers, its panorama.
    pub(super) no_environment: (wgpu::TextureView, wgpu::TextureView),
}

pub(super) fn frame_layout(device: &wgpu::Device) -> wgpu::BindGroupLayout {
    use crate::gpu::resources::{sampler_entry, texture_entry, uniform_entry};
    let vis =
        wgpu::ShaderStages::FRAGMENT | wgpu::ShaderStages::COMPUTE | wgpu::ShaderStages::VERTEX;
    let lut = |binding| {
        texture_entry(
            binding,
            vis,
            wgpu::TextureSampleType::Float { filterable: false },
            false,
        )
    };
    let sampler = |binding, kind| sampler_entry(binding, vis, kind);
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some("frame"),
        entries: &[
            uniform_entry(0, vis),
            texture_entry(1, vis, wgpu::TextureSampleType::Depth, true),
            sampler(2, wgpu::SamplerBindingType::Comparison),
            lut(3),
            lut(4),
            sampler(5, wgpu::SamplerBindingType::Filtering),
            texture_entry(6, vis, wgpu::TextureSampleType::Uint, true),
            texture_entry(
                7,
                vis,
                wgpu::TextureSampleType::Float { filterable: true },
                true,
            ),
            sampler(8, wgpu::SamplerBindingType::Filtering),
            texture_entry(
                9,
                vis,
                wgpu::TextureSampleType::Float { filterable: true },
                false,
            ),
            // The shadow maps rasterised in compute: their depth words and translucent entry
            // words (shadow_compute.rs).
            crate::gpu::resources::storage_buffer_entry_in(10, vis, true),
            crate::gpu::resources::storage_buffer_entry_in(11, vis, true),
        ],
    })
}

pub(super) fn frame_bind_group(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    buffer: &wgpu::Buffer,
    shadow: &shadow::ShadowPass,
    r: &FrameResources,
    environment: (&wgpu::TextureView, &wgpu::TextureView),
) -> wgpu::BindGroup {
    use wgpu::BindingResource as R;
    let (raster_depth, compute_words) = shadow.depth_bindings();
    let resources = [
        buffer.as_entire_binding(),
        R::TextureView(raster_depth),
        R::Sampler(&r.shadow_sampler),
        R::TextureView(&r.beckmann),
        R::TextureView(&r.rho_dt),
        R::Sampler(&r.linear),
        R::TextureView(shadow.tsm_array_view()),
        R::TextureView(environment.0),
        R::Sampler(&r.env_sampler),
        R::TextureView(environment.1),
        compute_words.as_entire_binding(),
        shadow.tsm_words().as_entire_binding(),
    ];
    crate::gpu::resources::bind_group_in_order(device, "frame", layout, resources)
}

impl SkinRenderer {
    /// Writes the frame uniform (nothing when it is what the buffer holds: a still camera under
    /// still lights).
    pub(super) fn write_frame(&self, ctx: &crate::gpu::GpuContext, frame: FrameUniform) {
        self.frame_written
            .write(&ctx.queue, &self.frame_buffer, frame);
    }

    /// The frame bind group again, over the shadow maps and the environment as they are now.
    pub(super) fn remake_frame_bind_group(&mut self, ctx: &crate::gpu::GpuContext) {
        let views = match &self.environment {
            Some(e) => (&e.view, &e.panorama),
            None => (
                &self.frame_resources.no_environment.0,
                &self.frame_resources.no_environment.1,
            ),
        };
        self.frame_bg = frame_bind_group(
            &ctx.device,
            &self.frame_layout,
            &self.frame_buffer,
            &self.shadow,
            &self.frame_resources,
            views,
        );
    }

    /// The host's lights followed by the environment's sources that fit beside them (as
    /// directional lights that cast shadows and add to the diffuse only), without allocating.
    pub(super) fn scene_lights(&self, lights: &[Light]) -> ([Light; MAX_LIGHTS], usize) {
        let user = lights.len().min(MAX_LIGHTS);
        let sources = self
            .environment
            .as_ref()
            .map_or(0, |e| e.sources_as_lights(user));
        let all = std::array::from_fn(|i| match (&self.environment, i) {
            (_, i) if i < user => lights[i].clone(),
            (Some(e), i) if i < user + sources => {
                let s = &e.settings;
                s.light.source_light(i - user, s.rotate_deg, s.intensity)
            }
            _ => Light::default_key(),
        });
        (all, user + sources)
    }

    pub(super) fn frame_uniform(
        &self,
        camera: &CameraView,
        lights: &[Light],
        view: DebugView,
    ) -> FrameUniform {
        let s = &self.settings;
        let (center, radius) = self.world_sphere();
        let user_lights = lights.len().min(MAX_LIGHTS);
        let (all, count) = self.scene_lights(lights);
        let lights = &all[..count];
        let mut lu = [LightUniform::zeroed(); MAX_LIGHTS];
        let mut layer = 0.0;
        for (index, (dst, l)) in lu.iter_mut().zip(lights).enumerate() {
            // The environment's sources: no specular (the prefiltered panorama holds it).
            let diffuse_only = if index >= user_lights { 1.0 } else { 0.0 };
            let vp = shadow::light_view_proj(l, center, radius);
            let rad = [
                l.color[0] * l.intensity,
                l.color[1] * l.intensity,
                l.color[2] * l.intensity,
                0.0,
            ];
            // Layers past those allocated (only a view drawn before any frame) give no shadow.
            let layers = l.shadow_layers() as f32;
            let shadow_layer = if layers > 0.0 && layer + layers <= self.shadow.layers() as f32 {
                let v = layer;
                layer += layers;
                v
            } else {
                -1.0
            };
            *dst = match &l.kind {
                LightKind::Directional { from } => {
                    let d = from.normalize_or(Vec3::Z);
                    LightUniform {
                        kind: [0.0, shadow_layer, 0.0, 0.0],
                        dir_pos: [d.x, d.y, d.z, 0.0],
                        axis: [0.0, 0.0, 0.0, diffuse_only],
                        radiance: rad,
                        view_proj: vp.to_cols_array(),
                    }
                }
                LightKind::Spot {
                    position,
                    target,
                    cone_deg,
                } => {
                    let axis = (*target - *position).normalize_or(-Vec3::Z);
                    let ref_d = (*target - *position).length().max(1e-6);
                    LightUniform {
                        kind: [
                            1.0,
                            shadow_layer,
                            (0.5 * cone_deg.to_radians()).cos(),
                            ref_d,
                        ],
                        dir_pos: [position.x, position.y, position.z, 1.0],
                        axis: [axis.x, axis.y, axis.z, 0.0],
                        radiance: rad,
                        view_proj: vp.to_cols_array(),
                    }
                }
                LightKind::Point {
                    position,
                    reference_distance,
                } => {
                    // The cube faces' projection: depth range and tan of the half field of view
                    // (common.wgsl's point_shadow_coord projects with them).
                    let (near, far) = shadow::light_depth_range(l, center, radius);
                    let k = shadow::cube_face_scale(self.shadow.size);
                    LightUniform {
                        kind: [2.0, shadow_layer, 0.0, *reference_distance],
                        dir_pos: [position.x, position.y, position.z, 1.0],
                        axis: [near, far, k, diffuse_only],
                        radiance: rad,
                        view_proj: vp.to_cols_array(),
                    }
                }
            };
        }
        let mut gaussians = [[0.0f32; 4]; 8];
        for (dst, g) in gaussians.iter_mut().zip(&self.profiles[0].0.gaussians) {
            *dst = [
                g.weight[0] as f32,
                g.weight[1] as f32,
                g.weight[2] as f32,
                g.variance_mm2 as f32,
            ];
        }
        let output = match view {
            DebugView::Diffuse => 1,
            DebugView::Specular => 2,
            DebugView::Thickness => 3,
            DebugView::Transmitted => 4,
            DebugView::Occlusion => 5,
            _ => 0,
        };
        let roughness = s.roughness.clamp(0.02, 1.0);
        let env = match &self.environment {
            Some(e) => e.uniform(roughness, count - user_lights),
            None => environment::hemisphere_uniform(s.ambient_sky, s.ambient_ground),
        };
        let view_proj = camera.view_projection();
        let eye = camera.eye();
        let rotation = glam::Mat4::from_mat3(glam::Mat3::from_mat4(self.transform) / self.scale);
        FrameUniform {
            view_proj: view_proj.to_cols_array(),
            inv_view_proj: view_proj.inverse().to_cols_array(),
            model: self.transform.to_cols_array(),
            model_rotation: rotation.to_cols_array(),
            eye: [eye.x, eye.y, eye.z, self.mm_per_world_unit()],
            env_irradiance: env.irradiance,
            env_specular_share: env.specular_share,
            env: env.env,
            background: [
                s.background[0],
                s.background[1],
                s.background[2],
                self.shows_environment() as u32 as f32,
            ],
            params0: [s.mix, roughness, s.rho_s, s.exposure],
            params1: [
                s.irradiance_size as f32,
                self.chain.count() as f32,
                lights.len().min(MAX_LIGHTS) as f32,
                self.shadow.size as f32,
            ],
            flags: [s.sss as u32, s.specular as u32, s.tsm as u32, output],
            gaussians,
            lights: lu,
            lobes: match s.dual_lobe {
                Some(l) => [l.m1, l.m2, l.mix, 1.0],
                None => [roughness, roughness, 0.0, 0.0],
            },
            profile_info: [
                self.profiles.len() as f32,
                self.shadow.in_compute() as u32 as f32,
                self.chain
                    .first_half_resolution()
                    .unwrap_or(self.chain.count()) as f32,
                0.0,
            ],
            profiles: std::array::from_fn(|k| {
                std::array::from_fn(|i| {
                    self.profiles
                        .get(k)
                        .and_then(|(p, _)| p.gaussians.get(i))
                        .map_or([0.0; 4], |g| {
                            [
                                g.weight[0] as f32,
                                g.weight[1] as f32,
                                g.weight[2] as f32,
                                0.0,
                            ]
                        })
                })
            }),
        }
    }

    /// The shadow (and translucent shadow) layers of the shadow-casting lights, in light order:
    /// one per directional or spot light, six per point light (its cube faces, in
    /// [`shadow::CUBE_FACES`] order); none past the layers allocated. (Without allocating.)
    pub(super) fn shadow_views(
        &self,
        lights: &[Light],
    ) -> ([shadow::ShadowView; MAX_SHADOW_LAYERS], usize) {
        let (all, count) = self.scene_lights(lights);
        let lights = &all[..count];
        let (center, radius) = self.world_sphere();
        let mut views = [shadow::ShadowView {
            view_proj: glam::Mat4::IDENTITY,
            model: self.transform,
            light: [0.0; 4],
            sees_model: false,
        }; MAX_SHADOW_LAYERS];
        let available = self.shadow.layers().min(MAX_SHADOW_LAYERS);
        let mut count = 0;
        for l in lights.iter().filter(|l| l.casts_shadow) {
            let layers = l.shadow_layers();
            if count + layers > available {
                break;
            }
            let light = match &l.kind {
                LightKind::Directional { from } => {
                    let d = from.normalize_or(Vec3::Z);
                    [d.x, d.y, d.z, 0.0]
                }
                LightKind::Spot { position, .. } | LightKind::Point { position, .. } => {
                    [position.x, position.y, position.z, 1.0]
                }
            };
            for (face, dst) in views[count..count + layers].iter_mut().enumerate() {
                let (view_proj, sees_model) = match &l.kind {
                    LightKind::Point { position, .. } => {
                        let (near, far) = shadow::light_depth_range(l, center, radius);
                        let size = self.shadow.size;
                        (
                            shadow::cube_face_view_proj(*position, face, near, far, size),
                            shadow::cube_face_sees(*position, face, center, radius, size),
                        )
                    }
                    _ => (shadow::light_view_proj(l, center, radius), true),
                };
                *dst = shadow::ShadowView {
                    view_proj,
                    model: self.transform,
                    light,
                    sees_model,
                };
            }
            count += layers;
        }
        (views, count)
    }

    /// Shadow-map layers the frame's lights need (the host's and the environment's sources).
    pub(super) fn shadow_layers_needed(&self, lights: &[Light]) -> usize {
        let (all, count) = self.scene_lights(lights);
        all[..count].iter().map(Light::shadow_layers).sum()
    }

    /// Refuses lights whose shadows need more than [`MAX_SHADOW_LAYERS`] layers, and grows the
    /// shadow maps to what they need (then the frame bind group is made again and every layer
    /// and atlas redrawn).
    pub(super) fn make_shadow_layers(
        &mut self,
        ctx: &crate::gpu::GpuContext,
        lights: &[Light],
    ) -> Result<(), super::RenderError> {
        let needed = self.shadow_layers_needed(lights);
        if needed > MAX_SHADOW_LAYERS {
            return Err(super::RenderError::TooManyShadowLayers {
                needed,
                max: MAX_SHADOW_LAYERS,
            });
        }
        if self
            .shadow
            .ensure_layers(&ctx.device, &self.mesh, needed as u32)
        {
            self.remake_frame_bind_group(ctx);
            self.shadow_layers_drawn = Default::default();
            self.lighting_key = None;
        }
        Ok(())
    }
}

impl SkinRenderer {
    /// The model's bounding sphere in the world.
    pub(super) fn world_sphere(&self) -> (Vec3, f32) {
        super::host::world_sphere(&self.transform, self.scale, self.center, self.radius)
    }
}

/// What the lit atlases depend on: the frame uniform without the camera and the output view.
pub(super) fn lighting_key(frame: &FrameUniform) -> FrameUniform {
    let mut k = *frame;
    k.view_proj = [0.0; 16];
    k.inv_view_proj = [0.0; 16];
    k.background = [0.0; 4];
    k.eye = [0.0, 0.0, 0.0, frame.eye[3]];
    k.flags[3] = 0;
    k
}
