//! The `nngtl` command line (the library's [`nngtl::cli`]), with the crate's strategies.

fn main() -> std::process::ExitCode {
    nngtl::cli::main()
}
