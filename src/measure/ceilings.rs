//! What this adapter's memory paths reach, measured (`dermis bench --ceilings`): kernels that do
//! nothing but one kind of traffic over a side² grid (2048², the atlas's, unless
//! `--irradiance-size` says otherwise: 1024² is a half-resolution layer's): a storage-texture
//! write of each format the frame writes, a texture copied through the shader, a blur's taps
//! from a texture and from a storage buffer, storage buffers read and written, atomics on
//! storage words as the compute rasteriser keeps depths, a fragment shader's fill; each timed by
//! timestamp queries, the median of `repeats`.
//! A pass's floor is its traffic over these rates: the ceilings of the paths it uses on this card,
//! not a datasheet's.

use crate::gpu::timing::PassTimer;
use crate::gpu::{GpuContext, GpuError};

/// The probes' WGSL (ceilings.wgsl).
pub const SHADER: &str = include_str!("ceilings.wgsl");

/// The grid's side by default (the atlas's).
pub const SIZE: u32 = 2048;
/// The grid's side must be a multiple of this (the buffer probes' dispatch).
pub const SIDE_STEP: u32 = 256;
/// Loads a texel of the taps kernel makes.
pub const TAPS: u32 = 16;

/// One path's ceiling.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Ceiling {
    /// What the kernel does.
    pub path: &'static str,
    /// Median GPU time of one pass over the grid, milliseconds.
    pub median_ms: f64,
    /// Texels (or pixels) written, per pass.
    pub texels: u64,
    /// Bytes read and written, per pass (loads of one texel counted once: the taps' neighbours
    /// are cache hits).
    pub bytes: u64,
    /// Texture loads, per pass (the taps kernel; 0 for the others).
    pub loads: u64,
}

impl Ceiling {
    /// Texels written a second, 10⁹.
    pub fn gtexels_per_s(&self) -> f64 {
        self.texels as f64 / (self.median_ms * 1e6)
    }
    /// Bytes moved a second, 10¹².
    pub fn tb_per_s(&self) -> f64 {
        self.bytes as f64 / (self.median_ms * 1e9)
    }
    /// Texture loads a second, 10⁹.
    pub fn gloads_per_s(&self) -> f64 {
        self.loads as f64 / (self.median_ms * 1e6)
    }
}

/// How a kernel covers the grid: 8 × 8 texels a workgroup, or 64 words a workgroup.
#[derive(Clone, Copy)]
enum Grid {
    Texels,
    Words,
    /// A quarter of Texels' workgroups (2 × 2 texels an invocation).
    Quads,
    /// A quarter of Words' workgroups (four words an invocation).
    WordQuads,
}

struct Probe {
    path: &'static str,
    entry: &'static str,
    grid: Grid,
    /// Bytes read and written per texel, and loads per texel.
    bytes: u64,
    loads: u64,
}

const PROBES: [Probe; 12] = [
    Probe {
        path: "write Rgba16Float storage texture",
        entry: "write_rgba16f",
        grid: Grid::Texels,
        bytes: 8,
        loads: 0,
    },
    Probe {
        path: "write Rgba16Float, 2×2 an invocation",
        entry: "write_rgba16f_quad",
        grid: Grid::Quads,
        bytes: 8,
        loads: 0,
    },
    Probe {
        path: "write Rgba32Float storage texture",
        entry: "write_rgba32f",
        grid: Grid::Texels,
        bytes: 16,
        loads: 0,
    },
    Probe {
        path: "write R32Float storage texture",
        entry: "write_r32f",
        grid: Grid::Texels,
        bytes: 4,
        loads: 0,
    },
    Probe {
        path: "load + write Rgba16Float",
        entry: "copy_rgba16f",
        grid: Grid::Texels,
        bytes: 16,
        loads: 1,
    },
    Probe {
        path: "16 loads + write Rgba16Float",
        entry: "taps_rgba16f",
        grid: Grid::Texels,
        bytes: 16,
        loads: TAPS as u64,
    },
    Probe {
        path: "16 word loads + write word",
        entry: "taps_words",
        grid: Grid::Texels,
        bytes: 32,
        loads: TAPS as u64,
    },
    Probe {
        path: "write word + Rgba16Float texel",
        entry: "write_word_and_rgba16f",
        grid: Grid::Texels,
        bytes: 24,
        loads: 0,
    },
    Probe {
        path: "read + write storage buffer",
        entry: "copy_words",
        grid: Grid::Words,
        bytes: 32,
        loads: 0,
    },
    Probe {
        path: "write storage buffer",
        entry: "write_words",
        grid: Grid::Words,
        bytes: 16,
        loads: 0,
    },
    Probe {
        path: "write storage buffer, 4 an invocation",
        entry: "write_words_quad",
        grid: Grid::WordQuads,
        bytes: 16,
        loads: 0,
    },
    Probe {
        path: "atomicMax, one a storage word",
        entry: "atomic_words_max",
        grid: Grid::Words,
        bytes: 8,
        loads: 0,
    },
];

/// Every probe, and the fragment fill, over a `side`² grid (a multiple of [`SIDE_STEP`]),
/// `repeats` times each; `Err` where the adapter has no
/// timestamp queries (nothing to time by) or a pass fails.
pub fn measure(ctx: &GpuContext, repeats: u32, side: u32) -> Result<Vec<Ceiling>, GpuError> {
    if side == 0 || !side.is_multiple_of(SIDE_STEP) {
        return Err(GpuError::Readback(format!(
            "the ceilings' grid side {side} is not a multiple of {SIDE_STEP}"
        )));
    }
    if !ctx.timestamps {
        return Err(GpuError::Readback(
            "this adapter has no timestamp queries: the ceilings cannot be timed".into(),
        ));
    }
    let device = &ctx.device;
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("ceilings"),
        source: wgpu::ShaderSource::Wgsl(SHADER.into()),
    });
    let texture = |label, format, usage| {
        crate::gpu::resources::texture_2d(device, label, (side, side), 1, format, usage)
    };
    use wgpu::TextureFormat as F;
    use wgpu::TextureUsages as U;
    let rgba16 = texture(
        "ceiling rgba16f",
        F::Rgba16Float,
        U::STORAGE_BINDING | U::RENDER_ATTACHMENT,
    );
    let rgba32 = texture("ceiling rgba32f", F::Rgba32Float, U::STORAGE_BINDING);
    let r32 = texture("ceiling r32f", F::R32Float, U::STORAGE_BINDING);
    let src = texture("ceiling source", F::Rgba16Float, U::TEXTURE_BINDING);
    let words = |label| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: side as u64 * side as u64 * 16,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        })
    };
    let (src_words, dst_words) = (words("ceiling source words"), words("ceiling words"));
    let atomic_words = words("ceiling atomic words");
    let views = [&rgba16, &rgba32, &r32, &src].map(|t| t.create_view(&Default::default()));
    let constants = [("SIZE", side as f64), ("TAPS", TAPS as f64)];
    let passes: Vec<(wgpu::ComputePipeline, wgpu::BindGroup)> = PROBES
        .iter()
        .map(|p| {
            let pipeline = crate::gpu::resources::compute_pipeline(
                device, p.entry, None, &module, p.entry, &constants,
            );
            // The auto layout holds the bindings the entry point uses, and only those.
            let used: &[u32] = match p.entry {
                "write_rgba16f" | "write_rgba16f_quad" => &[0],
                "write_rgba32f" => &[1],
                "write_r32f" => &[2],
                "copy_rgba16f" | "taps_rgba16f" => &[0, 3],
                "copy_words" | "taps_words" => &[4, 5],
                "write_word_and_rgba16f" => &[0, 5],
                "atomic_words_max" => &[6],
                _ => &[5],
            };
            let entries: Vec<(u32, wgpu::BindingResource)> = used
                .iter()
                .map(|&binding| {
                    let resource = match binding {
                        0..=3 => wgpu::BindingResource::TextureView(&views[binding as usize]),
                        4 => src_words.as_entire_binding(),
                        5 => dst_words.as_entire_binding(),
                        _ => atomic_words.as_entire_binding(),
                    };
                    (binding, resource)
                })
                .collect();
            let bind_group = crate::gpu::resources::bind_group_at(
                device,
                p.entry,
                &pipeline.get_bind_group_layout(0),
                &entries,
            );
            (pipeline, bind_group)
        })
        .collect();
    let fill = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("ceiling fill"),
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs_fill"),
            compilation_options: Default::default(),
            buffers: &[],
        },
        primitive: Default::default(),
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs_fill"),
            compilation_options: Default::default(),
            targets: &[Some(F::Rgba16Float.into())],
        }),
        multiview_mask: None,
        cache: None,
    });

    let mut timer = PassTimer::new(ctx, PROBES.len() as u32 + 1);
    let mut times: Vec<Vec<f64>> = vec![Vec::new(); PROBES.len() + 1];
    // One round untimed first (pipelines and memory warmed).
    for round in 0..=repeats {
        timer.begin_frame();
        let mut enc = device.create_command_encoder(&Default::default());
        for (p, (pipeline, bind_group)) in PROBES.iter().zip(&passes) {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(p.entry),
                timestamp_writes: timer.compute_writes(p.path),
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bind_group, &[]);
            match p.grid {
                Grid::Texels => pass.dispatch_workgroups(side / 8, side / 8, 1),
                Grid::Words => pass.dispatch_workgroups(1024, side * side / 64 / 1024, 1),
                Grid::Quads => pass.dispatch_workgroups(side / 16, side / 16, 1),
                Grid::WordQuads => pass.dispatch_workgroups(1024, side * side / 256 / 1024, 1),
            }
        }
        {
            let mut pass = enc.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("ceiling fill"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &views[0],
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
                        store: wgpu::StoreOp::Store,
                    },
                })],
                depth_stencil_attachment: None,
                timestamp_writes: timer.render_writes("fragment fill Rgba16Float"),
                occlusion_query_set: None,
                multiview_mask: None,
            });
            pass.set_pipeline(&fill);
            pass.draw(0..3, 0..1);
        }
        timer.resolve(&mut enc);
        ctx.queue.submit([enc.finish()]);
        let read = timer.read(ctx)?;
        if round > 0 {
            for (t, (_, ms)) in times.iter_mut().zip(read) {
                t.push(ms);
            }
        }
    }
    let texels = side as u64 * side as u64;
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let mut out: Vec<Ceiling> = PROBES
        .iter()
        .zip(times.iter_mut())
        .map(|(p, t)| Ceiling {
            path: p.path,
            median_ms: median(t),
            texels,
            bytes: texels * p.bytes,
            loads: texels * p.loads,
        })
        .collect();
    out.push(Ceiling {
        path: "fragment fill Rgba16Float",
        median_ms: median(times.last_mut().expect("the fill's times")),
        texels,
        bytes: texels * 8,
        loads: 0,
    });
    Ok(out)
}
