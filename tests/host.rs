//! dermis inside someone else's wgpu program (issue 16): a device the test made itself, a target
//! and a depth buffer it cleared and drew into itself, instances placed by transforms.

mod common;

use dermis::gpu::{GpuContext, read_texture_rgba8, readback::read_texture_f32};
use dermis::render::{
    Background, CameraView, CompositeMode, DebugView, RenderSettings, SkinRenderer, Target,
    model_bounds,
};
use dermis::scene::camera::Camera;
use dermis::scene::light::{Light, LightKind};
use dermis::scene::mesh::Model;
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;
use glam::{Mat4, Quat, Vec3};

const SIZE: (u32, u32) = (256, 256);
const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// What a host application has: its own instance, adapter, device and queue, requested with
/// the limits dermis documents, and no dermis code in their making.
struct Host {
    instance: wgpu::Instance,
    adapter: wgpu::Adapter,
    device: wgpu::Device,
    queue: wgpu::Queue,
}

fn host() -> Host {
    let instance = wgpu::Instance::new(dermis::gpu::instance_descriptor());
    let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
        power_preference: wgpu::PowerPreference::HighPerformance,
        ..Default::default()
    }))
    .expect("an adapter (lavapipe in CI)");
    let (device, queue) =
        pollster::block_on(adapter.request_device(&dermis::gpu::device_descriptor(&adapter)))
            .expect("a device");
    Host {
        instance,
        adapter,
        device,
        queue,
    }
}

fn settings() -> RenderSettings {
    RenderSettings {
        width: SIZE.0,
        height: SIZE.1,
        irradiance_size: 256,
        shadow_size: 512,
        mm_per_unit: HEAD_MM_PER_UNIT,
        // These tests compare pixels exactly across targets and instances; FXAA blends each
        // pixel with its neighbours (tests/antialias.rs measures it).
        anti_aliasing: dermis::render::AntiAliasing::None,
        ..RenderSettings::default()
    }
}

fn head() -> Model {
    builtin_head(HeadDetail::COARSE)
}

fn camera_for(model: &Model) -> Camera {
    let (min, max) = model_bounds(model);
    Camera::framing(min, max, SIZE.0 as f32 / SIZE.1 as f32)
}

fn texture(device: &wgpu::Device, label: &str, format: wgpu::TextureFormat) -> wgpu::Texture {
    device.create_texture(&wgpu::TextureDescriptor {
        label: Some(label),
        ..descriptor(format)
    })
}

/// The host's own drawing: a flat rectangle (NDC x0..x1, y0..y1) of one colour at clip depth `z`,
/// depth-tested `Less`, writing depth if `write_depth`.
fn quad_pipeline(
    device: &wgpu::Device,
    rect: [f32; 4],
    z: f32,
    color: [f32; 4],
    write_depth: bool,
) -> wgpu::RenderPipeline {
    let f = |v: f32| format!("{v:.6}");
    let wgsl = format!(
        "@vertex fn vs(@builtin(vertex_index) i: u32) -> @builtin(position) vec4<f32> {{
            let c = vec2<f32>(f32(i & 1u), f32((i >> 1u) & 1u));
            let xy = mix(vec2<f32>({}, {}), vec2<f32>({}, {}), c);
            return vec4<f32>(xy, {}, 1.0);
        }}
        @fragment fn fs() -> @location(0) vec4<f32> {{ return vec4<f32>({}, {}, {}, {}); }}",
        f(rect[0]),
        f(rect[1]),
        f(rect[2]),
        f(rect[3]),
        f(z),
        f(color[0]),
        f(color[1]),
        f(color[2]),
        f(color[3])
    );
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("host quad"),
        source: wgpu::ShaderSource::Wgsl(wgsl.into()),
    });
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("host quad"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::TriangleStrip,
            ..Default::default()
        },
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(write_depth),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(COLOR_FORMAT.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

fn host_pass(
    encoder: &mut wgpu::CommandEncoder,
    color: &wgpu::TextureView,
    depth: &wgpu::TextureView,
    clear: Option<wgpu::Color>,
    pipeline: &wgpu::RenderPipeline,
) {
    let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
        label: Some("host"),
        color_attachments: &[Some(wgpu::RenderPassColorAttachment {
            view: color,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                load: clear.map_or(wgpu::LoadOp::Load, wgpu::LoadOp::Clear),
                store: wgpu::StoreOp::Store,
            },
        })],
        depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
            view: depth,
            depth_ops: Some(wgpu::Operations {
                load: if clear.is_some() {
                    wgpu::LoadOp::Clear(1.0)
                } else {
                    wgpu::LoadOp::Load
                },
                store: wgpu::StoreOp::Store,
            }),
            stencil_ops: None,
        }),
        timestamp_writes: None,
        occlusion_query_set: None,
        multiview_mask: None,
    });
    pass.set_pipeline(pipeline);
    pass.draw(0..4, 0..1);
}

/// Where the model covers the image: the HDR image's alpha after a frame.
fn coverage(ctx: &GpuContext, renderer: &SkinRenderer) -> Vec<bool> {
    let (hdr, channels) = read_texture_f32(ctx, renderer.hdr_texture()).expect("read hdr");
    hdr.chunks_exact(channels as usize)
        .map(|p| p[3] > 0.5)
        .collect()
}

fn pixel(img: &[u8], i: usize) -> [u8; 4] {
    [img[4 * i], img[4 * i + 1], img[4 * i + 2], img[4 * i + 3]]
}

fn max_channel_difference(a: [u8; 4], b: [u8; 4]) -> u8 {
    (0..3).map(|c| a[c].abs_diff(b[c])).max().unwrap()
}

#[test]
fn a_host_device_draws_its_scene_and_the_head_in_one_frame_sharing_depth() {
    draws_into_the_hosts_frame(CompositeMode::Raster);
    // The visibility buffer against the host's depth (the tone map then a fragment pass into the
    // host's target).
    draws_into_the_hosts_frame(CompositeMode::Compute);
}

fn draws_into_the_hosts_frame(composite: CompositeMode) {
    let host = host();
    let ctx = GpuContext::from_host(&host.instance, &host.adapter, &host.device, &host.queue)
        .expect("dermis accepts the host's device");
    let model = head();
    let s = RenderSettings {
        composite,
        // lavapipe's anisotropic filter in compute takes its footprint from the neighbouring
        // invocations (tests/visibility.rs): where the host's rectangle leaves them without work,
        // the pixels beside it would filter otherwise. Trilinear there.
        anisotropy: if composite == CompositeMode::Compute {
            1
        } else {
            settings().anisotropy
        },
        ..settings()
    };
    let mut renderer = SkinRenderer::new(&ctx, &model, &Profile::skin(), s).unwrap();
    assert_eq!(
        renderer.composite_in_compute(),
        composite == CompositeMode::Compute,
        "{composite}: the adapter must have primitive indices (lavapipe has)"
    );
    let camera = camera_for(&model);
    let lights = [Light::default_key()];

    // The head alone, as dermis draws it into a target of the host's, and where it covers the
    // image (into a host's target the tone map is a fragment pass, whichever the composite).
    let alone_texture = texture(&host.device, "alone", COLOR_FORMAT);
    let alone_view = alone_texture.create_view(&Default::default());
    let mut encoder = host.device.create_command_encoder(&Default::default());
    renderer
        .draw(
            &ctx,
            &mut encoder,
            &renderer.camera_view(&camera),
            &lights,
            DebugView::Final,
            Target::image(&alone_view),
        )
        .unwrap();
    host.queue.submit([encoder.finish()]);
    let alone = read_texture_rgba8(&ctx, &alone_texture).unwrap();
    let head_mask = coverage(&ctx, &renderer);

    // The host's frame: cleared, a near rectangle over the left 40% (in front of the head), the
    // head drawn into it with the host's depth, then a far rectangle over everything (behind the
    // head: seen only where neither the head nor the near rectangle wrote depth).
    let color = texture(&host.device, "host colour", COLOR_FORMAT);
    let depth = texture(&host.device, "host depth", DEPTH_FORMAT);
    let color_view = color.create_view(&Default::default());
    let depth_view = depth.create_view(&Default::default());
    let near_color = [0.8, 0.1, 0.1, 1.0];
    let far_color = [0.1, 0.7, 0.2, 1.0];
    let near = quad_pipeline(
        &host.device,
        [-1.0, -1.0, -0.2, 1.0],
        0.001,
        near_color,
        true,
    );
    let far = quad_pipeline(
        &host.device,
        [-1.0, -1.0, 1.0, 1.0],
        0.9999,
        far_color,
        false,
    );
    let mut encoder = host.device.create_command_encoder(&Default::default());
    let clear = wgpu::Color {
        r: 0.0,
        g: 0.0,
        b: 0.3,
        a: 1.0,
    };
    host_pass(&mut encoder, &color_view, &depth_view, Some(clear), &near);
    let camera_view = renderer.camera_view(&camera);
    renderer
        .draw(
            &ctx,
            &mut encoder,
            &camera_view,
            &lights,
            DebugView::Final,
            Target::over(&color_view, &depth_view),
        )
        .unwrap();
    host_pass(&mut encoder, &color_view, &depth_view, None, &far);
    host.queue.submit([encoder.finish()]);
    let frame = read_texture_rgba8(&ctx, &color).unwrap();

    let (w, h) = (SIZE.0 as usize, SIZE.1 as usize);
    let near_px = pixel(&frame, h / 2 * w + 2);
    let far_px = pixel(&frame, 2 * w + w - 3);
    assert!(max_channel_difference(near_px, far_px) > 50);
    let (mut hidden, mut shown, mut background) = (0, 0, 0);
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let in_near = (x as f32 + 0.5) / w as f32 * 2.0 - 1.0 < -0.2;
            let got = pixel(&frame, i);
            if in_near {
                // The host's nearer object hides the head.
                assert_eq!(
                    got, near_px,
                    "{composite}: ({x}, {y}) is in front of the head"
                );
                hidden += head_mask[i] as usize;
            } else if head_mask[i] {
                // The head, as dermis alone draws it: the far rectangle is behind it (its
                // depth was written for the host).
                let d = max_channel_difference(got, pixel(&alone, i));
                assert!(
                    d <= 2,
                    "{composite}: ({x}, {y}): {got:?} against {:?} alone",
                    pixel(&alone, i)
                );
                shown += 1;
            } else {
                // dermis left the host's pixels alone, and its depth too.
                assert_eq!(got, far_px, "{composite}: ({x}, {y}) has no head");
                background += 1;
            }
        }
    }
    assert!(
        hidden > 500,
        "the near rectangle hides {hidden} head pixels"
    );
    assert!(shown > 2000, "{shown} head pixels shown");
    assert!(background > 2000, "{background} background pixels");
}

/// `light` moved by `m` (a rotation, uniform scale and translation).
fn moved_light(light: &Light, m: Mat4) -> Light {
    let kind = match &light.kind {
        LightKind::Directional { from } => LightKind::Directional {
            from: m.transform_vector3(*from).normalize(),
        },
        LightKind::Spot {
            position,
            target,
            cone_deg,
        } => LightKind::Spot {
            position: m.transform_point3(*position),
            target: m.transform_point3(*target),
            cone_deg: *cone_deg,
        },
        LightKind::Point {
            position,
            reference_distance,
        } => LightKind::Point {
            position: m.transform_point3(*position),
            // A uniform scale s: the same light at s times the distance.
            reference_distance: reference_distance * m.transform_vector3(Vec3::X).length(),
        },
    };
    Light {
        kind,
        ..light.clone()
    }
}

fn moved_camera(camera: &Camera, m: Mat4, scale: f32) -> Camera {
    Camera {
        eye: m.transform_point3(camera.eye),
        target: m.transform_point3(camera.target),
        up: m.transform_vector3(camera.up).normalize(),
        near: camera.near * scale,
        far: camera.far * scale,
        ..camera.clone()
    }
}

/// A spot from the right behind the head (light through the ears: the translucent shadow maps)
/// beside the key light.
fn two_lights(model: &Model) -> [Light; 2] {
    let (min, max) = model_bounds(model);
    let c = (min + max) * 0.5;
    let r = (max - min).length() * 0.5;
    [
        Light::default_key(),
        Light {
            kind: LightKind::Spot {
                position: c + Vec3::new(1.5 * r, 0.3 * r, -2.0 * r),
                target: c,
                cone_deg: 50.0,
            },
            color: [1.0, 0.9, 0.8],
            intensity: 2.0,
            casts_shadow: true,
        },
    ]
}

#[test]
fn moving_the_model_the_camera_and_the_lights_together_changes_nothing() {
    // Turned about +Y (the hemisphere ambient's up stays up), scaled and moved: every distance in
    // millimetres is the same, so the image must be too. A pass that forgot the transform (a
    // normal not turned, a shadow map framed on the untransformed model, mm per unit not divided
    // by the scale) would light or blur the head differently.
    let ctx = common::gpu();
    let model = head();
    let mut renderer = SkinRenderer::new(&ctx, &model, &Profile::skin(), settings()).unwrap();
    let camera = camera_for(&model);
    let lights = two_lights(&model);
    let still = renderer
        .render_image(&ctx, &camera, &lights, DebugView::Final)
        .unwrap();
    let mask = coverage(&ctx, &renderer);

    let scale = 1.7;
    let m = Mat4::from_scale_rotation_translation(
        Vec3::splat(scale),
        Quat::from_rotation_y(0.9),
        Vec3::new(0.3, -0.2, 0.5),
    );
    renderer.set_transform(m).unwrap();
    let camera_moved = moved_camera(&camera, m, scale);
    let lights_moved = lights.clone().map(|l| moved_light(&l, m));
    let moved = renderer
        .render_image(&ctx, &camera_moved, &lights_moved, DebugView::Final)
        .unwrap();
    let skin: Vec<usize> = (0..mask.len()).filter(|&i| mask[i]).collect();
    assert!(skin.len() > 5000);
    let diffs: Vec<u8> = skin
        .iter()
        .map(|&i| max_channel_difference(pixel(&still, i), pixel(&moved, i)))
        .collect();
    let worst = *diffs.iter().max().unwrap();
    let mean = diffs.iter().map(|&d| d as f64).sum::<f64>() / diffs.len() as f64;
    eprintln!("moved together: mean {mean:.3}, worst {worst} levels");
    // Measured on lavapipe: mean 0.002, worst 3 levels (f32 rounding of the moved positions).
    assert!(
        mean < 0.05 && worst <= 4,
        "moved: mean {mean:.3}, worst {worst} levels"
    );

    // The same with the lights left where they were: the check sees a change of lighting.
    let unlit = renderer
        .render_image(&ctx, &camera_moved, &lights, DebugView::Final)
        .unwrap();
    let mean_unmoved_lights = skin
        .iter()
        .map(|&i| max_channel_difference(pixel(&still, i), pixel(&unlit, i)) as f64)
        .sum::<f64>()
        / skin.len() as f64;
    eprintln!("lights left behind: mean {mean_unmoved_lights:.2} levels");
    assert!(mean_unmoved_lights > 5.0, "{mean_unmoved_lights:.2} levels");

    assert!(
        renderer
            .set_transform(Mat4::from_scale(Vec3::new(1.0, 2.0, 1.0)))
            .is_err()
    );
}

/// The default profile with every variance times `k`: a different skin, to tell instances apart.
fn widened(k: f64) -> Profile {
    let mut p = Profile::skin();
    for g in &mut p.gaussians {
        g.variance_mm2 *= k;
    }
    p.name = format!("skin, variances x{k}");
    p
}

#[test]
fn two_instances_with_their_own_transforms_and_profiles_each_match_a_render_of_itself() {
    let ctx = common::gpu();
    let model = head();
    let (min, max) = model_bounds(&model);
    let width = (max - min).x;
    let camera = {
        let mut c = camera_for(&model);
        // Back far enough to see two heads side by side.
        c.eye = c.target + (c.eye - c.target) * 2.2;
        c.far *= 3.0;
        c
    };
    let lights = [Light::default_key()];
    let instances = [
        (
            Profile::skin(),
            Mat4::from_rotation_translation(
                Quat::from_rotation_y(0.4),
                Vec3::new(-0.58 * width, 0.0, 0.0),
            ),
        ),
        (
            widened(6.0),
            Mat4::from_rotation_translation(
                Quat::from_rotation_y(-0.5),
                Vec3::new(0.58 * width, 0.0, -0.1 * width),
            ),
        ),
    ];
    let mut renderers: Vec<SkinRenderer> = instances
        .iter()
        .map(|(profile, m)| {
            let mut r = SkinRenderer::new(&ctx, &model, profile, settings()).unwrap();
            r.set_transform(*m).unwrap();
            r
        })
        .collect();

    // Each alone, and where it covers the image.
    let mut alone = Vec::new();
    let mut masks = Vec::new();
    for r in &mut renderers {
        alone.push(
            r.render_image(&ctx, &camera, &lights, DebugView::Final)
                .unwrap(),
        );
        masks.push(coverage(&ctx, r));
    }

    // Both in one frame: one colour target and one depth buffer, cleared by the host.
    let color = texture(&ctx.device, "frame", COLOR_FORMAT);
    let depth = texture(&ctx.device, "depth", DEPTH_FORMAT);
    let color_view = color.create_view(&Default::default());
    let depth_view = depth.create_view(&Default::default());
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    {
        let _clear = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("clear"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &color_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color {
                        r: 0.02,
                        g: 0.02,
                        b: 0.025,
                        a: 1.0,
                    }),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &depth_view,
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
    }
    for r in &mut renderers {
        let view = r.camera_view(&camera);
        let target = Target {
            color: Some(&color_view),
            background: Background::Keep,
            depth: Some(&depth_view),
        };
        r.draw(&ctx, &mut encoder, &view, &lights, DebugView::Final, target)
            .unwrap();
    }
    ctx.queue.submit([encoder.finish()]);
    let frame = read_texture_rgba8(&ctx, &color).unwrap();

    // Where one instance is and the other is not, the frame is that instance alone (FLIP over
    // its own pixels, the rest of the image set to the background in both).
    let (w, h) = SIZE;
    let only = |k: usize, img: &[u8]| -> Vec<u8> {
        (0..masks[k].len())
            .flat_map(|i| {
                if masks[k][i] && !masks[1 - k][i] {
                    pixel(img, i)
                } else {
                    [0, 0, 0, 255]
                }
            })
            .collect()
    };
    for k in 0..2 {
        let pixels = (0..masks[k].len())
            .filter(|&i| masks[k][i] && !masks[1 - k][i])
            .count();
        assert!(
            pixels > 1500,
            "instance {k} shows {pixels} pixels of its own"
        );
        let errors = flip_map(w, h, &only(k, &frame), &only(k, &alone[k]));
        let mean = masked_mean(&errors, &masks[k], &masks[1 - k]);
        eprintln!("instance {k}: {pixels} pixels of its own, FLIP {mean:.5} against itself alone");
        assert!(
            mean < 0.01,
            "instance {k}: FLIP {mean:.4} against itself alone"
        );
    }
    // The check tells the two profiles apart: the first instance drawn with the second's
    // profile is far from the frame.
    let mut swapped = SkinRenderer::new(&ctx, &model, &instances[1].0, settings()).unwrap();
    swapped.set_transform(instances[0].1).unwrap();
    let other = swapped
        .render_image(&ctx, &camera, &lights, DebugView::Final)
        .unwrap();
    let errors = flip_map(w, h, &only(0, &frame), &only(0, &other));
    let apart = masked_mean(&errors, &masks[0], &masks[1]);
    eprintln!("instance 0 with the other's profile: FLIP {apart:.4}");
    assert!(
        apart > 0.02,
        "profiles 1 and 6x apart by FLIP {apart:.4} only"
    );
}

fn flip_map(w: u32, h: u32, a: &[u8], b: &[u8]) -> Vec<f32> {
    common::golden::flip_image(w, h, a, b).to_vec()
}

fn masked_mean(errors: &[f32], mine: &[bool], other: &[bool]) -> f32 {
    let (mut sum, mut n) = (0.0f64, 0usize);
    for i in 0..errors.len() {
        if mine[i] && !other[i] {
            sum += errors[i] as f64;
            n += 1;
        }
    }
    (sum / n.max(1) as f64) as f32
}

#[test]
fn targets_and_transforms_the_renderer_cannot_use_are_refused_with_a_reason() {
    let ctx = common::gpu();
    let model = head();
    let mut renderer = SkinRenderer::new(&ctx, &model, &Profile::skin(), settings()).unwrap();
    let camera = renderer.camera_view(&camera_for(&model));
    let lights = [Light::default_key()];
    let mut draw_into = |target: Target<'_>, camera: &CameraView| {
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        renderer
            .draw(
                &ctx,
                &mut encoder,
                camera,
                &lights,
                DebugView::Final,
                target,
            )
            .map(|_| ())
            .unwrap_err()
            .to_string()
    };
    let small = ctx.device.create_texture(&wgpu::TextureDescriptor {
        size: wgpu::Extent3d {
            width: 100,
            height: 100,
            depth_or_array_layers: 1,
        },
        ..descriptor(COLOR_FORMAT)
    });
    let view = small.create_view(&Default::default());
    let e = draw_into(Target::image(&view), &camera);
    assert!(e.contains("100x100") && e.contains("256x256"), "{e}");
    let wrong = ctx
        .device
        .create_texture(&descriptor(wgpu::TextureFormat::Rgba16Float));
    let view = wrong.create_view(&Default::default());
    let e = draw_into(Target::image(&view), &camera);
    assert!(e.contains("Rgba16Float"), "{e}");
    let depth16 = ctx
        .device
        .create_texture(&descriptor(wgpu::TextureFormat::Depth16Unorm));
    let ok = ctx.device.create_texture(&descriptor(COLOR_FORMAT));
    let (ok_view, d_view) = (
        ok.create_view(&Default::default()),
        depth16.create_view(&Default::default()),
    );
    let e = draw_into(Target::over(&ok_view, &d_view), &camera);
    assert!(e.contains("Depth16Unorm"), "{e}");
    let mut nan = camera;
    nan.view.w_axis.x = f32::NAN;
    let e = draw_into(Target::image(&ok_view), &nan);
    assert!(e.contains("NaN"), "{e}");

    // Output formats: an integer target is refused when the renderer is built; a float one
    // is taken.
    let int = SkinRenderer::with_output_format(
        &ctx,
        &model,
        &Profile::skin(),
        settings(),
        wgpu::TextureFormat::Rgba8Uint,
    );
    assert!(int.err().unwrap().to_string().contains("Rgba8Uint"));
    assert!(
        SkinRenderer::with_output_format(
            &ctx,
            &model,
            &Profile::skin(),
            settings(),
            wgpu::TextureFormat::Rgba16Float
        )
        .is_ok()
    );
}

fn descriptor(format: wgpu::TextureFormat) -> wgpu::TextureDescriptor<'static> {
    wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d {
            width: SIZE.0,
            height: SIZE.1,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    }
}

#[test]
fn a_unorm_target_without_srgb_gets_the_same_picture_as_an_srgb_one() {
    // The tone map applies the sRGB curve itself where the format does not.
    let ctx = common::gpu();
    let model = head();
    let camera = camera_for(&model);
    let lights = [Light::default_key()];
    let mut images = Vec::new();
    for format in [COLOR_FORMAT, wgpu::TextureFormat::Rgba8Unorm] {
        let mut r =
            SkinRenderer::with_output_format(&ctx, &model, &Profile::skin(), settings(), format)
                .unwrap();
        images.push(
            r.render_image(&ctx, &camera, &lights, DebugView::Final)
                .unwrap(),
        );
    }
    let worst = images[0]
        .iter()
        .zip(&images[1])
        .map(|(a, b)| a.abs_diff(*b))
        .max()
        .unwrap();
    assert!(
        worst <= 1,
        "sRGB by the format and by the shader differ by {worst} levels"
    );
}
