use std::process::ExitCode;

use clap::Parser;
use kiln::cli::{Cli, Command};

fn main() -> ExitCode {
    // Rust ignores SIGPIPE, so printing to a closed pipe (`kiln render … | head`) panics; a
    // command-line tool should end quietly there, as the default action does.
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to its default before any other thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("warn")).init();
    let cli = Cli::parse();
    kiln::limits::set_memory_limit(cli.memory_limit);
    kiln::limits::set_gpu_budget(cli.gpu_budget);
    let result = match &cli.command {
        Some(Command::Render(args)) => kiln::cli::render(args, cli.shaders.as_ref()),
        Some(Command::Watch(args)) => {
            kiln::cli::watch(args, cli.shaders.as_ref(), std::time::Duration::from_millis(cli.debounce_ms))
        }
        Some(Command::Check(args)) => kiln::cli::check(args, cli.shaders.as_ref()),
        Some(Command::Bench(args)) => kiln::cli::bench(args, cli.shaders.as_ref()),
        Some(Command::New(args)) => kiln::cli::new_file(args),
        Some(Command::Sheet(args)) => kiln::cli::sheet(args),
        Some(Command::ExportModel(args)) => kiln::cli::export_model(args),
        Some(Command::Info(args)) => kiln::cli::info(args),
        // Its own exit codes: 1 for a threshold exceeded, 2 for bad input.
        Some(Command::Diff(args)) => return kiln::cli::diff(args),
        None => kiln::app::run(kiln::app::Options {
            scene: cli.scene.clone().or(cli.scene_flag.clone()),
            shaders: cli.shaders.clone(),
            exit_after_frames: cli.exit_after_frames,
            debounce: std::time::Duration::from_millis(cli.debounce_ms),
            screenshot: cli.screenshot.clone(),
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::FAILURE
        }
    }
}
