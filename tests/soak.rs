//! Soak: the same renderer drawing frame after frame headless, as `dermis bench` does, with the
//! key light turning so that nothing is cached. Resident memory must stop growing after warm-up
//! (under 1 % from the warm-up frames to the last ones) and the GPU must report no validation
//! error. 1,000 frames in CI; 10,000 behind `--ignored` (numbers in docs/ROBUSTNESS.md).
//!
//! Resident memory is read every frame. lavapipe's resident size steps up and back by a few MiB
//! from one frame to the next (its worker threads' scratch memory), so each end is the *lowest*
//! reading over a window of frames: a leak raises that floor, a passing spike does not. A step
//! in the last third of the run (a one-off arena, or a leak's start) has it run as long again.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use dermis::gpu::{AdapterChoice, GpuContext};
use dermis::render::{DebugView, RenderSettings, SkinRenderer};
use dermis::scene::camera::Camera;
use dermis::scene::light::{Light, LightKind};
use dermis::scene::procedural::{HEAD_MM_PER_UNIT, HeadDetail, builtin_head};
use dermis::skin::profile::Profile;

/// Resident set size of this process in bytes (Linux: /proc/self/statm, field 2, in pages).
fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("/proc/self/statm (Linux)");
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|p| p.parse().ok())
        .expect("statm's resident field");
    pages * 4096
}

struct Soak {
    frames: u32,
    warmup: u32,
    /// Lowest resident bytes over the [`WINDOW`] frames after warm-up and over the last ones.
    warm: u64,
    end: u64,
    /// Highest resident bytes after warm-up.
    peak: u64,
    /// (frame, resident bytes) every `frames / 20` frames.
    samples: Vec<(u32, u64)>,
    errors: Vec<String>,
    seconds: f64,
}

impl Soak {
    fn growth(&self) -> f64 {
        (self.end as f64 - self.warm as f64) / self.warm as f64
    }

    /// The frames after warm-up at which the resident memory had risen since the sample before.
    fn rises(&self) -> Vec<u32> {
        let after: Vec<&(u32, u64)> = self
            .samples
            .iter()
            .filter(|(f, _)| *f > self.warmup)
            .collect();
        after
            .windows(2)
            .filter(|w| w[1].1 > w[0].1)
            .map(|w| w[1].0)
            .collect()
    }

    /// Whether the memory grew by steps only: at most two rises, none in the run's last third
    /// (see `check`).
    fn steps_only(&self) -> bool {
        let rises = self.rises();
        let last_third = self.frames - (self.frames - self.warmup) / 3;
        rises.len() <= 2 && rises.iter().all(|&f| f <= last_third)
    }

    /// Whether it grew past 1% by at most two steps, one of them in the last third: a one-off
    /// step or the start of a leak, which `soak` follows further.
    fn late_step(&self) -> bool {
        self.growth() >= 0.01 && self.rises().len() <= 2 && !self.steps_only()
    }

    fn report(&self) -> String {
        let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
        let series: Vec<String> = self
            .samples
            .iter()
            .map(|(f, b)| format!("{f}:{:.1}", mib(*b)))
            .collect();
        format!(
            "soak {} frames (warm-up {}): resident {:.1} MiB after warm-up, {:.1} MiB at the end (lowest \
             of {WINDOW} frames each), peak {:.1} MiB, growth {:+.3} %, {} GPU errors, {:.1} s ({:.1} \
             ms/frame)\n  MiB by frame: {}",
            self.frames,
            self.warmup,
            mib(self.warm),
            mib(self.end),
            mib(self.peak),
            self.growth() * 100.0,
            self.errors.len(),
            self.seconds,
            self.seconds * 1e3 / self.frames as f64,
            series.join(" ")
        )
    }
}

/// Frames over which each end's resident size is taken (the lowest reading).
const WINDOW: usize = 50;

/// Soaks share one process; two at once would read each other's memory.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

fn soak(frames: u32, warmup: u32) -> Soak {
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|p| p.into_inner());
    let ctx = GpuContext::headless(&AdapterChoice::from_env_or(None))
        .expect("a GPU adapter (lavapipe in CI)");
    let errors = Arc::new(Mutex::new(Vec::new()));
    {
        let errors = errors.clone();
        ctx.device
            .on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                errors.lock().unwrap().push(e.to_string());
            }));
    }
    let model = builtin_head(HeadDetail::default());
    let settings = RenderSettings {
        width: 64,
        height: 48,
        irradiance_size: 64,
        shadow_size: 64,
        mm_per_unit: HEAD_MM_PER_UNIT,
        ..RenderSettings::default()
    };
    let mut renderer =
        SkinRenderer::new(&ctx, &model, &Profile::skin(), settings).expect("the renderer builds");
    let (lo, hi) = dermis::render::model_bounds(&model);
    let camera = Camera::framing(lo, hi, 64.0 / 48.0);
    let base = [Light::default_key()];
    let target = renderer.output_texture().create_view(&Default::default());
    let mut resident = Vec::with_capacity(frames as usize);
    let started = Instant::now();
    let mut frame = |f: u32, resident: &mut Vec<u64>| {
        let lights: Vec<Light> = base
            .iter()
            .map(|l| {
                let mut l = l.clone();
                if let LightKind::Directional { from } = &mut l.kind {
                    *from = glam::Quat::from_rotation_y(0.002 * f as f32) * *from;
                }
                l
            })
            .collect();
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("soak frame"),
            });
        let cmd = ctx
            .checked("a soak frame", || {
                renderer
                    .encode_frame(&ctx, &mut enc, &camera, &lights, DebugView::Final, &target)
                    .map(|()| enc.finish())
            })
            .unwrap_or_else(|e| panic!("frame {f}: {e}"))
            .unwrap_or_else(|e| panic!("frame {f}: {e}"));
        ctx.queue.submit([cmd]);
        renderer
            .timer()
            .read_frame(&ctx)
            .unwrap_or_else(|e| panic!("frame {f}: {e}"));
        ctx.wait_idle().unwrap_or_else(|e| panic!("frame {f}: {e}"));
        resident.push(resident_bytes());
    };
    for f in 1..=frames {
        frame(f, &mut resident);
    }
    let summary = |resident: &[u64]| summarize(resident, warmup, &errors, started);
    let s = summary(&resident);
    if !s.late_step() {
        return s;
    }
    // A step late in the run is an arena growing once or a leak starting: follow it as long
    // again, so that it falls in the run's first two thirds and any rise after it in the last.
    for f in frames + 1..=2 * frames - warmup {
        frame(f, &mut resident);
    }
    summary(&resident)
}

/// The soak's figures over the resident sizes of its frames.
fn summarize(resident: &[u64], warmup: u32, errors: &Mutex<Vec<String>>, started: Instant) -> Soak {
    let frames = resident.len() as u32;
    let after = &resident[warmup as usize..];
    let warm = *after[..WINDOW.min(after.len())].iter().min().unwrap();
    let end = *after[after.len().saturating_sub(WINDOW)..]
        .iter()
        .min()
        .unwrap();
    let peak = *after.iter().max().unwrap();
    let every = (frames as usize / 20).max(1);
    let samples = (every..=frames as usize)
        .step_by(every)
        .map(|f| (f as u32, resident[f - 1]))
        .collect();
    let errors = errors.lock().unwrap().clone();
    Soak {
        frames,
        warmup,
        warm,
        end,
        peak,
        samples,
        errors,
        seconds: started.elapsed().as_secs_f64(),
    }
}

fn check(s: &Soak) {
    let report = s.report();
    println!("{report}");
    assert!(
        s.errors.is_empty(),
        "GPU errors during the soak: {:?}\n{report}",
        s.errors
    );
    // A leak grows the resident memory steadily: one of 100 bytes a frame or more moves it by a
    // page (4 KiB) within every sample's 50 frames, so nearly every sample rises. A one-off step
    // (an allocator arena or a driver pool growing once: +5 MiB at frame 550 in one run, +5.9% at
    // 300 in another) rises once and stays. Growth over 1% passes only as at most two such steps,
    // none in the last third of the run (a step there, +37 MiB at frame 900 of 1,000 in one run,
    // has the soak run as long again first: `soak`).
    let rises = s.rises();
    assert!(
        s.growth() < 0.01 || s.steps_only(),
        "resident memory grew {:.2} % after warm-up, rising at frames {rises:?}\n{report}",
        s.growth() * 100.0
    );
}

#[test]
fn soak_1000_frames_keeps_memory_flat() {
    check(&soak(1000, 200));
}

#[test]
#[ignore = "long: 10,000 frames (a few minutes on lavapipe); run with --ignored"]
fn soak_10000_frames_keeps_memory_flat() {
    check(&soak(10_000, 200));
}
