//! The `spgcrack` binary: the command line natively, the explorer on a canvas
//! in the browser (wasm32, started by `web/index.html`).

#[cfg(not(target_arch = "wasm32"))]
fn main() -> std::process::ExitCode {
    spgcrack::cli::main()
}

#[cfg(target_arch = "wasm32")]
fn main() {
    spgcrack::web::start();
}
