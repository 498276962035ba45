//! The `raps` binary: parses arguments and hands over to [`raps::cli`].
use std::process::ExitCode;

fn main() -> ExitCode {
    // raps is headless. Mesa's implicit Vulkan layer `VK_LAYER_MESA_device_select` connects
    // to a Wayland display while adapters are enumerated and, with no session (no
    // XDG_RUNTIME_DIR, as on servers and CI), prints "error: XDG_RUNTIME_DIR is invalid"
    // twice. raps picks its adapter itself, so the layer is switched off there, unless the
    // user set NODEVICE_SELECT themselves.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none()
        && std::env::var_os("NODEVICE_SELECT").is_none()
    {
        // SAFETY: first statement of main, before any thread exists.
        unsafe { std::env::set_var("NODEVICE_SELECT", "1") };
    }
    match raps::cli::run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
