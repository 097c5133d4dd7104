//! Soak: the same renderer drawing frame after frame headless, as `dermis bench` does, with the
//! key light turning so that nothing is cached. Resident memory must not leak after warm-up and
//! the GPU must report no validation error. 1,000 frames in CI; 10,000 behind `--ignored`
//! (numbers in docs/ROBUSTNESS.md).
//!
//! Resident memory is read every frame. lavapipe's resident size steps up and back by a few MiB
//! from one frame to the next (its worker threads' scratch memory), so every figure is the
//! *lowest* reading over a window of frames (the floor): a leak raises the floor, a passing
//! spike does not. The allocator and the driver also grow an arena once in a while, or give one
//! back (+26 MiB at frame 300 and −22 MiB at 900 in one CI run): a step, not a leak. So the run
//! fails when the floor rises over the run's last third as fast as a leak that would add 1 %
//! over the whole run after warm-up. A rise late in the run (a step there, or a leak's start)
//! has it run as long again first, so that a step falls before the last third and a leak keeps
//! rising through it. A leak of 6 KiB a frame, put in on purpose, failed it (+1.3 %).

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

/// Frames over which each floor is taken (the lowest reading).
const WINDOW: usize = 50;

/// The growth, from warm-up to the end, that counts as a leak (1 %).
const LEAK: f64 = 0.01;

/// A soak's resident sizes, one per frame, and what the GPU reported.
struct Soak {
    warmup: usize,
    resident: Vec<u64>,
    errors: Vec<String>,
    seconds: f64,
}

impl Soak {
    fn frames(&self) -> usize {
        self.resident.len()
    }

    /// The lowest resident size over frames `from..to`.
    fn lowest(&self, from: usize, to: usize) -> u64 {
        *self.resident[from..to].iter().min().unwrap()
    }

    /// The lowest resident size over the [`WINDOW`] frames from `from`.
    fn floor(&self, from: usize) -> u64 {
        let from = from.min(self.frames() - WINDOW);
        self.lowest(from, from + WINDOW)
    }

    fn warm(&self) -> u64 {
        self.floor(self.warmup)
    }

    fn end(&self) -> u64 {
        self.floor(self.frames() - WINDOW)
    }

    fn peak(&self) -> u64 {
        *self.resident[self.warmup..].iter().max().unwrap()
    }

    /// The floor's growth from the first window after warm-up to the last.
    fn growth(&self) -> f64 {
        (self.end() as f64 - self.warm() as f64) / self.warm() as f64
    }

    /// The floor's rise over the run's last third, carried over the whole run after warm-up:
    /// what a leak as fast as that rise would add (a steady leak's equals [`Soak::growth`]; a
    /// step before the last third adds nothing). The floor here is the lowest reading over each
    /// half of the last third, so that memory that steps up and back within a half (a plateau
    /// of a few MiB for tens of frames) does not read as a rise; a steady leak's lowest reading
    /// over a half is its first.
    fn late_growth(&self) -> f64 {
        let half = (self.frames() - self.warmup) / 6;
        let (a, b) = (self.frames() - 2 * half, self.frames() - half);
        let rise = self.lowest(b, self.frames()) as f64 - self.lowest(a, b) as f64;
        rise / half as f64 * (self.frames() - self.warmup) as f64 / self.warm() as f64
    }

    /// Whether the memory leaks: rising over the last third as fast as a leak that adds
    /// [`LEAK`] over the run. (Not the growth from warm-up: the allocator first hands a leak the
    /// free memory it already holds, 2.3 MiB of it in one run, so a leak shows late; and a
    /// step early in the run is no leak.)
    fn leaking(&self) -> bool {
        self.late_growth() >= LEAK
    }

    fn report(&self) -> String {
        let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
        let every = (self.frames() / 20).max(WINDOW);
        let series: Vec<String> = (0..self.frames() / every)
            .map(|i| {
                let block = &self.resident[i * every..(i + 1) * every];
                format!(
                    "{}:{:.1}",
                    (i + 1) * every,
                    mib(*block.iter().min().unwrap())
                )
            })
            .collect();
        format!(
            "soak {} frames (warm-up {}): resident {:.1} MiB after warm-up, {:.1} MiB at the end \
             (lowest of {WINDOW} frames each), peak {:.1} MiB, growth {:+.3} %, over the last third \
             {:+.3} % carried over the run, {} GPU errors, {:.1} s ({:.1} ms/frame)\n  lowest MiB \
             by {every} frames: {}",
            self.frames(),
            self.warmup,
            mib(self.warm()),
            mib(self.end()),
            mib(self.peak()),
            self.growth() * 100.0,
            self.late_growth() * 100.0,
            self.errors.len(),
            self.seconds,
            self.seconds * 1e3 / self.frames() as f64,
            series.join(" ")
        )
    }
}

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
    let started = Instant::now();
    let mut frame = |f: u32| {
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
        resident_bytes()
    };
    let mut s = Soak {
        warmup: warmup as usize,
        resident: Vec::with_capacity(2 * frames as usize),
        errors: Vec::new(),
        seconds: 0.0,
    };
    s.resident.extend((1..=frames).map(&mut frame));
    if s.leaking() {
        // A rise late in the run is an arena growing once or a leak starting: follow it as long
        // again, so that a step falls in the run's first two thirds and a leak keeps rising in
        // the last.
        s.resident
            .extend((frames + 1..=2 * frames - warmup).map(&mut frame));
    }
    s.errors = errors.lock().unwrap().clone();
    s.seconds = started.elapsed().as_secs_f64();
    s
}

fn check(s: &Soak) {
    let report = s.report();
    println!("{report}");
    assert!(
        s.errors.is_empty(),
        "GPU errors during the soak: {:?}\n{report}",
        s.errors
    );
    assert!(
        !s.leaking(),
        "resident memory rose over the run's last third as a leak of {:.2} % over the run would \
         (grown {:.2} % after warm-up)\n{report}",
        s.late_growth() * 100.0,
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

/// The judgement on made-up runs of 1,000 frames (warm-up 200), each frame's reading from `mib`
/// plus lavapipe's scratch memory on every other frame (+6 MiB).
fn made_up(frames: usize, mib: impl Fn(usize) -> f64) -> Soak {
    let resident = (1..=frames)
        .map(|f| {
            let scratch = if f % 2 == 0 { 6.0 } else { 0.0 };
            ((mib(f) + scratch) * 1024.0 * 1024.0) as u64
        })
        .collect();
    Soak {
        warmup: 200,
        resident,
        errors: Vec::new(),
        seconds: 0.0,
    }
}

#[test]
fn the_judgement_passes_steps_and_fails_leaks() {
    // The CI run that failed the earlier rule (three rises): +26 MiB at frame 300, a few pages
    // more at 600 and 700, −21.8 MiB at 900; the floor ends 1.3 % above warm-up.
    let ci = made_up(1000, |f| match f {
        ..300 => 337.9,
        300..600 => 364.0,
        600..700 => 364.05,
        700..900 => 364.1,
        _ => 342.3,
    });
    assert!(ci.growth() > LEAK, "{}", ci.report());
    assert!(!ci.leaking(), "{}", ci.report());
    // Flat with plateaus of +4 and +8 MiB, 37 frames each, every 111 frames, at any phase.
    for phase in (0..111).step_by(5) {
        let flat = made_up(1000, |f| 330.0 + 4.0 * (((f + phase) / 37) % 3) as f64);
        assert!(!flat.leaking(), "phase {phase}: {}", flat.report());
    }
    // A leak of 5 KiB a frame: +1.2 % over the 800 frames after warm-up; 4 KiB a frame is
    // under 1 %.
    let leak = |kib: f64| made_up(1000, move |f| 338.0 + kib * f as f64 / 1024.0);
    assert!(leak(5.0).leaking(), "{}", leak(5.0).report());
    assert!(!leak(4.0).leaking(), "{}", leak(4.0).report());
    // A leak in bursts, +8 MiB every 200 frames.
    let bursts = made_up(1000, |f| 338.0 + 8.0 * (f / 200) as f64);
    assert!(bursts.leaking(), "{}", bursts.report());
    // A step of +37 MiB at frame 860 of 1,000 is judged a leak (it may be one starting), and a
    // step when the run goes on as long again, flat after it, to 1,800. (A step in the run's
    // last sixth is not seen: that sixth's floor is its lowest reading, from before the step.)
    let late = |frames, at| made_up(frames, move |f| if f < at { 338.0 } else { 375.0 });
    assert!(late(1000, 860).leaking(), "{}", late(1000, 860).report());
    assert!(!late(1800, 860).leaking(), "{}", late(1800, 860).report());
    assert!(!late(1000, 900).leaking(), "{}", late(1000, 900).report());
    // A leak starting at frame 860 keeps rising through the longer run's last third.
    let starting = made_up(1800, |f| 338.0 + 0.01 * f.saturating_sub(860) as f64);
    assert!(starting.leaking(), "{}", starting.report());
}
