//! The browser build's entry point and its few browser services: starting the
//! explorer on the page's canvas (the solver steps inline, within a time budget
//! per animation frame), downloads, and a status line for the page (title and
//! `#status`) that tests and users can read.

pub mod page;

use crate::explorer::{Driver, Explorer};
use crate::session::launch::Launch;
use crate::session::{Budget, Command, Session};
use page::document;
use wasm_bindgen::JsCast;

/// Wall time the solver may use per animation frame, and the most steps it takes in one.
pub const FRAME_BUDGET: Budget = Budget::WallOrSteps(web_time::Duration::from_millis(8), 20);

fn show_error(text: &str) {
    if let Some(el) = document().and_then(|d| d.get_element_by_id("loading")) {
        el.set_text_content(Some(text));
        let _ = el.set_attribute("class", "error");
    }
    web_sys::console::error_1(&text.into());
}

/// Starts the explorer on the canvas `#spgcrack_canvas` with what the page's
/// address asks ([`Launch`]: `?scenario=NAME&set=KEY=VALUE&paused`; none: the
/// default benchmark, running). A bad address is shown in `#loading`.
pub fn start() {
    console_error_panic_hook::set_once();
    let query = web_sys::window().and_then(|w| w.location().search().ok()).unwrap_or_default();
    let launch = match Launch::from_query(&query) {
        Ok(l) => l,
        Err(e) => return show_error(&e),
    };
    wasm_bindgen_futures::spawn_local(async move {
        let Some(canvas) = document()
            .and_then(|d| d.get_element_by_id("spgcrack_canvas"))
            .and_then(|e| e.dyn_into::<web_sys::HtmlCanvasElement>().ok())
        else {
            return show_error("spgcrack: the page has no <canvas id=\"spgcrack_canvas\">");
        };
        let result = eframe::WebRunner::new()
            .start(
                canvas,
                eframe::WebOptions::default(),
                Box::new(move |cc| {
                    let Launch { source, overrides, paused } = launch;
                    let mut session = Session::new(&source, &overrides, None)?;
                    if !paused {
                        session.apply(Command::Run);
                    }
                    let driver = Driver::Inline { session: Box::new(session), budget: FRAME_BUDGET };
                    let explorer = Explorer::new(driver, source, cc.wgpu_render_state.as_ref())?;
                    Ok(Box::new(explorer.with_overrides(overrides).started_paused(paused)))
                }),
            )
            .await;
        match result {
            Ok(()) => {
                if let Some(el) = document().and_then(|d| d.get_element_by_id("loading")) {
                    el.remove();
                }
            }
            // A scenario or override the solver refuses arrives as a JS string.
            Err(e) => {
                show_error(&format!("spgcrack could not start: {}", e.as_string().unwrap_or_else(|| format!("{e:?}"))))
            }
        }
    });
}
