//! The `dermis` command line: render images headlessly, inspect and fit skin profiles, bake the
//! specular tables, measure the GPU's scattering against the analytic profile.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use dermis::cli;

#[derive(Parser, Debug)]
#[command(
    name = "dermis",
    version,
    about = "Real-time texture-space subsurface scattering for human skin (d'Eon & Luebke, GPU Gems 3 ch. 14)",
    long_about = "Real-time texture-space subsurface scattering for human skin, after d'Eon and Luebke \
                  (GPU Gems 3, chapter 14), on wgpu.\n\n\
                  Examples:\n  \
                  dermis render --out skin.png                       # the built-in head\n  \
                  dermis view                                        # the interactive viewer\n  \
                  dermis render --model head.glb --mm-per-unit 50.35 --flip-v --out lps.png\n  \
                  dermis render --debug-view gaussian:4 --out g4.png # an intermediate texture\n  \
                  dermis profile plot --preset skin1 --out skin1.png\n  \
                  dermis measure-profile --out profile.csv           # GPU chain vs R(r)\n\n\
                  Environment: WGPU_ADAPTER_NAME picks an adapter, WGPU_BACKEND a backend \
                  (vulkan, gl, metal, dx12), RUST_LOG=info shows more."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render one image (the built-in head unless --model or --scene says otherwise).
    Render(cli::render_cmd::RenderArgs),
    /// Open an interactive window: turn the head, move the lights, switch each term of the method
    /// on and off, see every intermediate and the per-pass GPU times.
    View(cli::view_cmd::ViewArgs),
    /// Measure the frame: per-pass GPU times (timestamp queries), CPU encode time, bandwidth
    /// against each pass's floor, fps; `--json` for scripts.
    Bench(cli::bench_cmd::BenchArgs),
    /// List the GPU adapters wgpu can see.
    Adapters,
    /// Show, fit and plot diffusion profiles.
    #[command(subcommand)]
    Profile(cli::profile_cmd::ProfileCommand),
    /// Bake the Beckmann and ρdt lookup tables to files (float and PNG).
    Lut(cli::lut_cmd::LutArgs),
    /// Run an impulse through the GPU scattering chain on a flat patch and write the measured
    /// radial profile next to the analytic R(r), as CSV.
    MeasureProfile(cli::measure_cmd::MeasureArgs),
    /// Light a slab of known thickness from behind and write the transmitted fraction (translucent
    /// shadow maps) next to Σ wᵢ·exp(−d²/2vᵢ), as CSV.
    MeasureTransmission(cli::transmission_cmd::TransmissionArgs),
    /// Compute the exact object-space answer on the CPU (the convolution over the surface by 3D
    /// distance) and report how far the GPU's texture-space result is from it, as JSON, with a
    /// picture of the error.
    Reference(cli::reference_cmd::ReferenceArgs),
}

fn main() -> ExitCode {
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    // A loader's panic on a malformed file becomes an error message, not a backtrace.
    dermis::scene::load::quiet_guarded_panics();
    let result = match &cli.command {
        Command::Render(args) => cli::render_cmd::run(args),
        Command::View(args) => cli::view_cmd::run(args),
        Command::Bench(args) => cli::bench_cmd::run(args),
        Command::Adapters => cli::adapters(),
        Command::Profile(cmd) => cli::profile_cmd::run(cmd),
        Command::Lut(args) => cli::lut_cmd::run(args),
        Command::MeasureProfile(args) => cli::measure_cmd::run(args),
        Command::MeasureTransmission(args) => cli::transmission_cmd::run(args),
        Command::Reference(args) => cli::reference_cmd::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {}", cli::describe_error(&err));
            ExitCode::from(cli::exit_code(&err))
        }
    }
}
