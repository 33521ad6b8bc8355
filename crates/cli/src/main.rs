//! # bundletrace, the command-line tool
//!
//! `bundletrace render [SCENE] -o OUT...` renders a scene file (TOML, Mitsuba 3 XML or OBJ), or
//! the built-in default scene (the thesis's Figure 10) when none is given;
//! `bundletrace info SCENE` describes one; `bundletrace compare A B` measures one image
//! against another. Arguments are parsed raw ([`args`]), then checked
//! and resolved against the scene ([`render`]). Every user error is printed as one line on
//! stderr and exits with code 2; no user error panics.

mod args;
mod compare;
mod info;
mod render;

use std::process::ExitCode;

use clap::Parser;

/// An error that is the user's to fix (bad input, bad option): exit code 2.
#[derive(Debug)]
pub struct UserError(pub String);

impl std::fmt::Display for UserError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UserError {}

/// A render stopped by `--time-limit`: its outputs are written, partly black; exit code 3.
#[derive(Debug)]
pub struct Stopped(pub String);

impl std::fmt::Display for Stopped {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Stopped {}

fn main() -> ExitCode {
    // Output into a closed pipe (`bundletrace info scene.xml | head`) ends the process
    // quietly, as it does other command-line tools, instead of panicking in `println!`.
    #[cfg(unix)]
    // SAFETY: restoring the default action of one signal, before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = args::Cli::parse();
    let result = match cli.command {
        args::Command::Render(r) => render::run(r),
        args::Command::Info(i) => info::run(&i),
        args::Command::Compare(c) => compare::run(&c),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            if e.downcast_ref::<UserError>().is_some() {
                ExitCode::from(2)
            } else if e.downcast_ref::<Stopped>().is_some() {
                ExitCode::from(3)
            } else {
                ExitCode::from(1)
            }
        }
    }
}
