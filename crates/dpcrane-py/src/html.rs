//! HTML for notebooks (`_repr_html_`): text escaped for an HTML table cell.

/// `text` with `&`, `<` and `>` escaped.
pub fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
