//! The browser build's entry point and its few browser services: starting the
//! explorer on the page's canvas (the solver steps inline, within a time budget
//! per animation frame), downloads, and a status line for the page (title and
//! `#status`) that tests and users can read.

use crate::explorer::{Driver, Explorer};
use crate::session::{Budget, Command, Session, Source};
use wasm_bindgen::JsCast;

/// Wall time the solver may use per animation frame, and the most steps it takes in one.
pub const FRAME_BUDGET: Budget = Budget::WallOrSteps(web_time::Duration::from_millis(8), 20);

fn document() -> Option<web_sys::Document> {
    web_sys::window()?.document()
}

fn show_error(text: &str) {
    if let Some(el) = document().and_then(|d| d.get_element_by_id("loading")) {
        el.set_text_content(Some(text));
        let _ = el.set_attribute("class", "error");
    }
    web_sys::console::error_1(&text.into());
}

/// Starts the explorer on the canvas `#spgcrack_canvas`, running the default scenario.
pub fn start() {
    console_error_panic_hook::set_once();
    wasm_bindgen_futures::spawn_local(async {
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
                Box::new(|cc| {
                    let source = Source::builtin("notched_plate").ok_or("the built-in plate is missing")?;
                    let mut session = Session::new(&source, &[], None)?;
                    session.apply(Command::Run);
                    let driver = Driver::Inline { session: Box::new(session), budget: FRAME_BUDGET };
                    Ok(Box::new(Explorer::new(driver, source, cc.wgpu_render_state.as_ref())?))
                }),
            )
            .await;
        match result {
            Ok(()) => {
                if let Some(el) = document().and_then(|d| d.get_element_by_id("loading")) {
                    el.remove();
                }
            }
            Err(e) => show_error(&format!("spgcrack could not start: {e:?}")),
        }
    });
}

/// Puts `text` in the page title and the `#status` element.
pub fn set_status(text: &str) {
    if let Some(d) = document() {
        d.set_title(&format!("spgcrack: {text}"));
        if let Some(el) = d.get_element_by_id("status") {
            el.set_text_content(Some(text));
        }
    }
}

/// Offers `bytes` as a download named `name`.
pub fn download(name: &str, bytes: &[u8], mime: &str) -> Result<(), String> {
    let err = |e: wasm_bindgen::JsValue| format!("download of {name} failed: {e:?}");
    let array = js_sys::Uint8Array::from(bytes);
    let parts = js_sys::Array::of1(&array);
    let options = web_sys::BlobPropertyBag::new();
    options.set_type(mime);
    let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options).map_err(err)?;
    let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(err)?;
    let document = document().ok_or("no document")?;
    let a: web_sys::HtmlAnchorElement =
        document.create_element("a").map_err(err)?.dyn_into().map_err(|_| "not an anchor".to_string())?;
    a.set_href(&url);
    a.set_download(name);
    a.click();
    // The URL is not revoked: some browsers cancel a download whose URL goes at once.
    Ok(())
}
