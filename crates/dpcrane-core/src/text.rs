//! User text as messages echo it: escaped and cut, so that every message is one short
//! line that cannot drive the terminal. A leaf: every module that names user input in a
//! message uses it (re-exported as `dpcrane_core::scenario::echo`).

/// Most characters of one piece of user text echoed in a message ([`echo`]), counted
/// after escaping, so that a message holding one or two echoes stays one short line.
pub const MAX_ECHO_CHARS: usize = 80;

/// Most characters of a whole message that is itself built from user text (a parser's
/// message, which quotes the input), counted after escaping.
pub const MAX_MESSAGE_CHARS: usize = 200;

/// User text as every message echoes it (field paths, values, file names, axis specs):
/// control characters (ESC, newlines, ...) and invisible direction overrides escaped as
/// `\u{1b}`, `\n`, ..., so that a message is one line and cannot drive the terminal,
/// then cut after [`MAX_ECHO_CHARS`] characters of the escaped text with the size of the
/// rest.
pub fn echo(text: &str) -> String {
    echo_within(text, MAX_ECHO_CHARS)
}

/// [`echo`] with another length limit (for a whole message that holds user text): the
/// escaped text is at most `max_chars` characters, then `… (N more bytes)` (N counts the
/// bytes of `text` not shown).
pub fn echo_within(text: &str, max_chars: usize) -> String {
    let mut out = String::new();
    let mut shown = 0usize;
    for (i, c) in text.char_indices() {
        let invisible = matches!(c, '\u{200b}'..='\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{feff}');
        let piece: String = if c.is_control() || invisible {
            c.escape_default().collect()
        } else {
            c.into()
        };
        let n = piece.chars().count();
        if shown + n > max_chars {
            out.push_str(&format!("… ({} more bytes)", text.len() - i));
            break;
        }
        shown += n;
        out.push_str(&piece);
    }
    out
}
