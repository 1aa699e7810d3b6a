//! The `wbc` command-line tool; the logic lives in [`wbc_host::cli`].

fn main() {
    std::process::exit(wbc_host::cli::run(std::env::args_os()));
}
