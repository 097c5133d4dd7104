//! A frame allocates nothing of dermis's own: recording a frame with a turning light and a
//! moving camera (shadows, irradiance, the chain or the screen-space blurs and their widths,
//! composite and tone map all redone), every
//! heap allocation on the recording thread is made inside wgpu (its command lists, trackers and
//! staging; wgpu 30 gives no way to record without them), none by dermis's code, in both
//! methods and both ways of running the passes (raster and compute). Each allocation is told by
//! its backtrace: the innermost frame that is wgpu's or dermis's decides.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::{Cell, RefCell};

use common::gpu;
use dermis::render::{DebugView, PassMode, RenderSettings, ScatterMethod, SkinRenderer};
use dermis::scene::camera::Camera;
use dermis::scene::light::{Light, LightKind};
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;

struct Counting;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    /// Per allocation counted: whether dermis made it, and where (the innermost frames).
    static SITES: RefCell<Vec<(bool, String)>> = const { RefCell::new(Vec::new()) };
}

/// Whether the innermost frame of `trace` that is wgpu's or dermis's is dermis's, and those
/// frames.
fn made_by_dermis(trace: &str) -> (bool, String) {
    let frames: Vec<&str> = trace
        .lines()
        .map(str::trim)
        .filter(|l| !l.starts_with("at "))
        .collect();
    for (i, f) in frames.iter().enumerate() {
        let own = f.contains("dermis::") && !f.contains("frame_allocations::");
        if own || f.contains("wgpu") {
            return (own, frames[i.saturating_sub(2)..=i].join(" <- "));
        }
    }
    (false, String::new())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // Off while the backtrace is taken (it allocates too) and while the thread panics (the
        // panic's own backtrace holds std's backtrace lock); try_with: a thread's locals may be
        // gone while it exits.
        if COUNTING.try_with(|on| on.replace(false)).unwrap_or(false) {
            if !std::thread::panicking() {
                let trace = std::backtrace::Backtrace::force_capture().to_string();
                let site = made_by_dermis(&trace);
                let _ = SITES.try_with(|s| s.borrow_mut().push(site));
            }
            let _ = COUNTING.try_with(|on| on.set(true));
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The allocations `f` makes on this thread.
fn allocations(f: impl FnOnce()) -> Vec<(bool, String)> {
    SITES.with(|s| s.borrow_mut().clear());
    COUNTING.with(|on| on.set(true));
    f();
    COUNTING.with(|on| on.set(false));
    SITES.with(|s| s.take())
}

/// The key light turned by `k` degrees about the up axis.
fn turned(k: u32) -> Light {
    let mut l = Light::default_key();
    if let LightKind::Directional { from } = &mut l.kind {
        *from = glam::Quat::from_rotation_y((k as f32).to_radians()) * *from;
    }
    l
}

#[test]
fn recording_a_frame_allocates_nothing_of_dermis_s_own() {
    // wgpu-core's debug builds take backtraces of their own (lock tracing, where
    // RUST_BACKTRACE asks for them) and allocate while they hold std's backtrace lock, which the
    // counting allocator's backtrace would wait on forever: theirs are turned off. Set before
    // anything in this process takes a backtrace (the setting is read once); this binary's only
    // test.
    // SAFETY: no other thread of this process reads the environment yet.
    unsafe { std::env::set_var("RUST_LIB_BACKTRACE", "0") };
    let ctx = gpu();
    let model = builtin_head(HeadDetail::COARSE);
    let (min, max) = dermis::render::model_bounds(&model);
    let camera = Camera::framing(min, max, 1.0);
    for method in ScatterMethod::ALL {
        for mode in [PassMode::Raster, PassMode::Compute] {
            let settings = RenderSettings {
                width: 128,
                height: 128,
                irradiance_size: 512,
                shadow_size: 256,
                mm_per_unit: HEAD_MM_PER_UNIT,
                method,
                composite: mode,
                shadow_maps: mode,
                visibility: mode,
                ..RenderSettings::default()
            };
            let mut r = SkinRenderer::new(&ctx, &model, &Profile::skin(), settings).unwrap();
            let target = r.output_texture().create_view(&Default::default());
            let mut counts = Vec::new();
            for k in 0..10 {
                let lights = [turned(k)];
                let turn = glam::Quat::from_rotation_y((k as f32).to_radians());
                let camera = Camera {
                    eye: camera.target + turn * (camera.eye - camera.target),
                    ..camera
                };
                let mut enc = ctx.device.create_command_encoder(&Default::default());
                let sites = allocations(|| {
                    r.encode_frame(&ctx, &mut enc, &camera, &lights, DebugView::Final, &target)
                        .unwrap();
                });
                ctx.queue.submit([enc.finish()]);
                ctx.device
                    .poll(wgpu::PollType::wait_indefinitely())
                    .unwrap();
                // The first frames build what is built once (shadow layers, caches).
                if k >= 4 {
                    let own: Vec<&String> = sites
                        .iter()
                        .filter(|(own, _)| *own)
                        .map(|(_, s)| s)
                        .collect();
                    assert!(
                        own.is_empty(),
                        "{method:?}, {mode:?}, frame {k}: dermis allocated {} times:\n{}",
                        own.len(),
                        own.iter()
                            .map(|s| s.as_str())
                            .collect::<Vec<_>>()
                            .join("\n")
                    );
                    counts.push(sites.len());
                }
            }
            eprintln!(
                "{method:?}, {mode:?} (shadows in compute: {}, visibility in compute: {}): \
                 allocations inside wgpu recording frames 5–10: {counts:?}",
                r.shadow_maps_in_compute(),
                r.visibility_in_compute()
            );
            // The allocations wgpu makes do not grow from frame to frame (they differ only by
            // whether a frame writes a uniform: the blurs' widths where the camera's depth range
            // changed).
            let first = counts[..counts.len() / 2].iter().max();
            assert_eq!(counts.iter().max(), first, "{counts:?}");
            assert!(counts[0] > 0, "no allocation seen: the counting is broken");
        }
    }
}
