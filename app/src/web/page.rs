//! The page services the explorer calls in the browser: the status line and
//! downloads. Nothing here knows the explorer, so it can call them without a
//! cycle back to the entry point.

use wasm_bindgen::JsCast;

/// The page's document.
pub(super) fn document() -> Option<web_sys::Document> {
    web_sys::window()?.document()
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
