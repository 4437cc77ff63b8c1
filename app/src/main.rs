//! The `spgcrack` binary.

fn main() -> std::process::ExitCode {
    spgcrack::cli::main()
}
