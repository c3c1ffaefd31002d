//! The `tapom` command line.

mod cli;

fn main() {
    // Rust ignores SIGPIPE, which turns a closed pipe (`tapom topology ... | head`) into a
    // panic in println!; the default action ends the process quietly, as a CLI should.
    #[cfg(unix)]
    // SAFETY: called first thing in main, before any other thread exists.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    std::process::exit(cli::run());
}
