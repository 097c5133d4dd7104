//! dermis inside a host application's own window and wgpu scene: the host makes the instance,
//! adapter, device and surface, draws a floor and a pedestal, and dermis draws the built-in head
//! into the same frame against the host's depth. The camera orbits; Esc or closing the window ends.
//!
//! ```sh
//! cargo run --release --example embed_winit
//! ```
//!
//! `DERMIS_EXAMPLE_FRAMES=N` closes the window after N frames (the tests build and may run it).

use std::sync::Arc;

use dermis::gpu::GpuContext;
use dermis::render::{RenderSettings, SkinRenderer, Target, model_bounds};
use dermis::scene::camera::Camera;
use dermis::scene::light::Light;
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;
use glam::Vec3;
use wgpu::util::DeviceExt;
use winit::application::ApplicationHandler;
use winit::event::{ElementState, KeyEvent, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

/// The host's scene: boxes drawn with one flat-shaded pipeline (WGSL below).
const HOST_SHADER: &str = r#"
struct Camera { view_proj: mat4x4<f32>, light: vec4<f32> }
@group(0) @binding(0) var<uniform> camera: Camera;
struct Out { @builtin(position) clip: vec4<f32>, @location(0) normal: vec3<f32>, @location(1) color: vec3<f32> }
@vertex fn vs(@location(0) p: vec3<f32>, @location(1) n: vec3<f32>, @location(2) c: vec3<f32>) -> Out {
    return Out(camera.view_proj * vec4<f32>(p, 1.0), n, c);
}
@fragment fn fs(in: Out) -> @location(0) vec4<f32> {
    let lambert = max(dot(normalize(in.normal), camera.light.xyz), 0.0);
    return vec4<f32>(in.color * (0.15 + 0.85 * lambert), 1.0);
}
"#;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Vertex {
    position: [f32; 3],
    normal: [f32; 3],
    color: [f32; 3],
}

/// An axis-aligned box from `min` to `max`, as 36 vertices with face normals.
fn cuboid(min: Vec3, max: Vec3, color: [f32; 3]) -> Vec<Vertex> {
    let mut out = Vec::new();
    for axis in 0..3 {
        for side in [-1.0f32, 1.0] {
            let n = Vec3::from_array(std::array::from_fn(|i| if i == axis { side } else { 0.0 }));
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let corner = |a: f32, b: f32| {
                let mut p = [0.0; 3];
                p[axis] = if side > 0.0 { max[axis] } else { min[axis] };
                p[u] = if a > 0.0 { max[u] } else { min[u] };
                p[v] = if b > 0.0 { max[v] } else { min[v] };
                Vertex {
                    position: p,
                    normal: n.to_array(),
                    color,
                }
            };
            let quad = [
                corner(-1., -1.),
                corner(1., -1.),
                corner(1., 1.),
                corner(-1., 1.),
            ];
            let order = if side > 0.0 {
                [0, 1, 2, 0, 2, 3]
            } else {
                [0, 2, 1, 0, 3, 2]
            };
            out.extend(order.iter().map(|&i| quad[i]));
        }
    }
    out
}

struct Scene {
    window: Arc<Window>,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    ctx: GpuContext,
    depth: wgpu::TextureView,
    pipeline: wgpu::RenderPipeline,
    vertices: wgpu::Buffer,
    vertex_count: u32,
    uniform: wgpu::Buffer,
    bind_group: wgpu::BindGroup,
    head: SkinRenderer,
    lights: [Light; 1],
    center: Vec3,
    distance: f32,
    start: std::time::Instant,
    frames: u64,
}

fn depth_view(device: &wgpu::Device, config: &wgpu::SurfaceConfiguration) -> wgpu::TextureView {
    device
        .create_texture(&wgpu::TextureDescriptor {
            label: Some("host depth"),
            size: wgpu::Extent3d {
                width: config.width,
                height: config.height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            // What dermis draws against (dermis::render::Target::depth).
            format: wgpu::TextureFormat::Depth32Float,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
            view_formats: &[],
        })
        .create_view(&Default::default())
}

impl Scene {
    fn new(window: Arc<Window>) -> Result<Self, Box<dyn std::error::Error>> {
        // The host's own instance, adapter and device (with the limits dermis documents).
        let instance = wgpu::Instance::new(dermis::gpu::instance_descriptor());
        let surface = instance.create_surface(window.clone())?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            compatible_surface: Some(&surface),
            ..Default::default()
        }))?;
        let (device, queue) =
            pollster::block_on(adapter.request_device(&dermis::gpu::device_descriptor(&adapter)))?;
        let ctx = GpuContext::from_host(&instance, &adapter, &device, &queue)?;

        let size = window.inner_size();
        let caps = surface.get_capabilities(&adapter);
        let format = caps
            .formats
            .iter()
            .copied()
            .find(|f| f.is_srgb())
            .unwrap_or(caps.formats[0]);
        let config = wgpu::SurfaceConfiguration {
            format,
            ..surface
                .get_default_config(&adapter, size.width.max(1), size.height.max(1))
                .ok_or("the adapter cannot present to this window")?
        };
        surface.configure(&device, &config);

        // dermis: the head, drawn into the surface's format at the window's size.
        let model = builtin_head(HeadDetail::default());
        let settings = RenderSettings {
            width: config.width,
            height: config.height,
            irradiance_size: 1024,
            mm_per_unit: HEAD_MM_PER_UNIT,
            ..RenderSettings::default()
        };
        let head =
            SkinRenderer::with_output_format(&ctx, &model, &Profile::skin(), settings, format)?;
        let (min, max) = model_bounds(&model);
        let center = (min + max) * 0.5;
        let extent = max - min;

        // The host's scene, in the head's units: a pedestal under the head and a floor.
        let top = min.y;
        let mut vertices = cuboid(
            Vec3::new(
                center.x - 0.35 * extent.x,
                top - 0.9 * extent.y,
                center.z - 0.35 * extent.z,
            ),
            Vec3::new(center.x + 0.35 * extent.x, top, center.z + 0.35 * extent.z),
            [0.55, 0.5, 0.45],
        );
        vertices.extend(cuboid(
            Vec3::new(
                center.x - 4.0 * extent.x,
                top - 0.95 * extent.y,
                center.z - 4.0 * extent.z,
            ),
            Vec3::new(
                center.x + 4.0 * extent.x,
                top - 0.9 * extent.y,
                center.z + 4.0 * extent.z,
            ),
            [0.25, 0.27, 0.3],
        ));
        let vertex_buffer = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("host scene"),
            contents: bytemuck::cast_slice(&vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let uniform = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("host camera"),
            size: 80,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("host scene"),
            source: wgpu::ShaderSource::Wgsl(HOST_SHADER.into()),
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("host scene"),
            layout: None,
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: std::mem::size_of::<Vertex>() as u64,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3],
                })],
            },
            primitive: wgpu::PrimitiveState {
                cull_mode: Some(wgpu::Face::Back),
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &[Some(format.into())],
            }),
            multiview_mask: None,
            cache: None,
        });
        let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("host camera"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: uniform.as_entire_binding(),
            }],
        });
        Ok(Self {
            depth: depth_view(&device, &config),
            window,
            surface,
            config,
            ctx,
            pipeline,
            vertices: vertex_buffer,
            vertex_count: vertices.len() as u32,
            uniform,
            bind_group,
            head,
            lights: [Light::default_key()],
            center,
            distance: 2.6 * extent.length(),
            start: std::time::Instant::now(),
            frames: 0,
        })
    }

    fn resize(&mut self, width: u32, height: u32) {
        if width == 0 || height == 0 {
            return;
        }
        self.config.width = width;
        self.config.height = height;
        self.surface.configure(&self.ctx.device, &self.config);
        self.depth = depth_view(&self.ctx.device, &self.config);
        self.head.resize(&self.ctx, width, height);
    }

    fn frame(&mut self) -> Result<(), Box<dyn std::error::Error>> {
        let texture = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(t)
            | wgpu::CurrentSurfaceTexture::Suboptimal(t) => t,
            wgpu::CurrentSurfaceTexture::Outdated | wgpu::CurrentSurfaceTexture::Lost => {
                self.surface.configure(&self.ctx.device, &self.config);
                return Ok(());
            }
            _ => return Ok(()),
        };
        let view = texture.texture.create_view(&Default::default());

        // The host's camera, orbiting the head: the same matrices serve both scenes.
        let t = self.start.elapsed().as_secs_f32() * 0.4;
        let eye = self.center + Vec3::new(t.sin(), 0.25, t.cos()) * self.distance;
        let camera = Camera {
            eye,
            target: self.center,
            up: Vec3::Y,
            fov_y_deg: 30.0,
            near: 0.05 * self.distance,
            far: 20.0 * self.distance,
        }
        .matrices(self.config.width as f32 / self.config.height as f32);
        let light = Light::default_key();
        let from = match light.kind {
            dermis::scene::light::LightKind::Directional { from } => from,
            _ => Vec3::Y,
        };
        let mut uniform = [0.0f32; 20];
        uniform[..16].copy_from_slice(&camera.view_projection().to_cols_array());
        uniform[16..19].copy_from_slice(&from.to_array());
        self.ctx
            .queue
            .write_buffer(&self.uniform, 0, bytemuck::cast_slice(&uniform));

        let mut encoder = self.ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("host scene"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color {
                            r: 0.03,
                            g: 0.035,
                            b: 0.05,
                            a: 1.0,
                        }),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.depth,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(1.0),
                        store: wgpu::StoreOp::Store,
                    }),
                    stencil_ops: None,
                }),
                timestamp_writes: None,
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.set_vertex_buffer(0, self.vertices.slice(..));
            pass.draw(0..self.vertex_count, 0..1);
        }
        // The head, over the host's frame and against its depth. The head's lighting is cached
        // while the light stands still: only the camera-dependent passes run each frame.
        self.head.draw(
            &self.ctx,
            &mut encoder,
            &camera,
            &self.lights,
            dermis::render::DebugView::Final,
            Target::over(&view, &self.depth),
        )?;
        self.ctx.queue.submit([encoder.finish()]);
        self.window.pre_present_notify();
        self.ctx.queue.present(texture);
        self.frames += 1;
        Ok(())
    }
}

#[derive(Default)]
struct App {
    scene: Option<Scene>,
    error: Option<Box<dyn std::error::Error>>,
    max_frames: Option<u64>,
}

impl ApplicationHandler for App {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.scene.is_some() {
            return;
        }
        let attrs = Window::default_attributes()
            .with_title("dermis inside a host application")
            .with_inner_size(winit::dpi::LogicalSize::new(960.0, 640.0));
        let made = event_loop
            .create_window(attrs)
            .map_err(Into::into)
            .and_then(|w| Scene::new(Arc::new(w)));
        match made {
            Ok(scene) => {
                scene.window.request_redraw();
                self.scene = Some(scene);
            }
            Err(e) => {
                self.error = Some(e);
                event_loop.exit();
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let Some(scene) = &mut self.scene else {
            return;
        };
        match event {
            WindowEvent::CloseRequested
            | WindowEvent::KeyboardInput {
                event:
                    KeyEvent {
                        logical_key: Key::Named(NamedKey::Escape),
                        state: ElementState::Pressed,
                        ..
                    },
                ..
            } => event_loop.exit(),
            WindowEvent::Resized(size) => scene.resize(size.width, size.height),
            WindowEvent::RedrawRequested => {
                if let Err(e) = scene.frame() {
                    self.error = Some(e);
                    event_loop.exit();
                    return;
                }
                if self.max_frames.is_some_and(|n| scene.frames >= n) {
                    event_loop.exit();
                    return;
                }
                scene.window.request_redraw();
            }
            _ => {}
        }
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let event_loop = EventLoop::new()?;
    event_loop.set_control_flow(ControlFlow::Poll);
    let mut app = App {
        max_frames: std::env::var("DERMIS_EXAMPLE_FRAMES")
            .ok()
            .and_then(|s| s.parse().ok()),
        ..App::default()
    };
    event_loop.run_app(&mut app)?;
    match app.error {
        Some(e) => Err(e),
        None => Ok(()),
    }
}
