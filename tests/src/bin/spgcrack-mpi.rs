//! The `spgcrack` program built with the `mpi` feature, for the MPI tests
//! (`tests/tests/mpi.rs` start it under `mpirun`).

fn main() -> std::process::ExitCode {
    spgcrack::cli::main()
}
