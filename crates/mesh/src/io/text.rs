//! Helpers shared by the ASCII readers: line and token iteration with line numbers, number
//! parsing, and error construction.

use crate::Error;

/// A parse error without a path (the caller attaches it with [`Error::with_path`]).
pub(crate) fn parse_error(location: impl Into<String>, message: impl Into<String>) -> Error {
    Error::Parse {
        path: Default::default(),
        location: location.into(),
        message: message.into(),
    }
}

/// `line N` (1-based) for error messages.
pub(crate) fn at_line(line: usize) -> String {
    format!("line {line}")
}

/// Iterator over the lines of a byte buffer: `(1-based line number, line without "\r\n")`.
pub(crate) struct Lines<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Lines<'a> {
    pub(crate) fn new(data: &'a [u8]) -> Self {
        Lines {
            data,
            pos: 0,
            line: 0,
        }
    }
}

impl Lines<'_> {
    /// Byte offset just past the last line returned.
    pub(crate) fn offset(&self) -> usize {
        self.pos
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);
    #[inline]
    fn next(&mut self) -> Option<Self::Item> {
        if self.pos >= self.data.len() {
            return None;
        }
        let rest = &self.data[self.pos..];
        let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        let mut line = &rest[..end];
        if let [head @ .., b'\r'] = line {
            line = head;
        }
        self.pos += end + 1;
        self.line += 1;
        Some((self.line, line))
    }
}

/// Split a line into whitespace-separated tokens.
#[inline]
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

/// A token as text for messages: printable ASCII as is, every other byte as `\xNN` (so
/// binary garbage never reaches a terminal raw), shortened to 40 bytes of input.
pub(crate) fn show(tok: &[u8]) -> String {
    let mut s = String::new();
    for &b in tok.iter().take(40) {
        if (0x20..0x7f).contains(&b) {
            s.push(b as char);
        } else {
            s.push_str(&format!("\\x{b:02x}"));
        }
    }
    if tok.len() > 40 {
        s.push('…');
    }
    s
}

/// The first byte of `data` that no text file holds — a control character other than tab,
/// CR, LF, vertical tab and form feed — as `(offset, byte)`. (Bytes above 0x7f are allowed:
/// Latin-1 comments and group names are common in real OBJ files.)
pub(crate) fn binary_byte(data: &[u8]) -> Option<(usize, u8)> {
    data.iter()
        .position(|&b| (b < 0x20 && !matches!(b, b'\t' | b'\n' | b'\r' | 0x0b | 0x0c)) || b == 0x7f)
        .map(|at| (at, data[at]))
}

/// The line and column (both 1-based) of byte `offset` of `data`.
pub(crate) fn line_column(data: &[u8], offset: usize) -> (usize, usize) {
    let before = &data[..offset.min(data.len())];
    let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
    let col = 1 + before.iter().rev().take_while(|&&b| b != b'\n').count();
    (line, col)
}

/// Parse a decimal floating-point number (accepts what Rust's `f64::from_str` accepts,
/// including `nan` and `inf`, which the readers then reject as non-finite).
#[inline]
pub(crate) fn parse_f64(tok: &[u8]) -> Option<f64> {
    std::str::from_utf8(tok).ok()?.parse::<f64>().ok()
}

/// Parse a decimal integer (optional sign).
#[inline]
pub(crate) fn parse_i64(tok: &[u8]) -> Option<i64> {
    // Fast path for plain digits; fall back to std for signs and overflow checks.
    if !tok.is_empty() && tok.len() <= 18 && tok.iter().all(u8::is_ascii_digit) {
        return Some(
            tok.iter()
                .fold(0i64, |acc, &d| acc * 10 + i64::from(d - b'0')),
        );
    }
    std::str::from_utf8(tok).ok()?.parse::<i64>().ok()
}

/// Parse a number that must be finite, or explain what is wrong.
pub(crate) fn finite_f64(
    tok: &[u8],
    what: &str,
    location: impl Fn() -> String,
) -> crate::Result<f64> {
    match parse_f64(tok) {
        Some(v) if v.is_finite() => Ok(v),
        Some(v) => Err(parse_error(
            location(),
            format!("{what} is {v} (not a finite number); fix or remove that entry"),
        )),
        None => Err(parse_error(
            location(),
            format!("expected a number for {what}, found '{}'", show(tok)),
        )),
    }
}

/// Parse a token as a count (non-negative integer that fits `u32`).
pub(crate) fn parse_count(
    tok: &[u8],
    what: &str,
    location: impl Fn() -> String,
) -> crate::Result<usize> {
    match parse_i64(tok) {
        Some(v) if (0..=i64::from(u32::MAX)).contains(&v) => Ok(v as usize),
        Some(v) => Err(parse_error(
            location(),
            format!(
                "{what} is {v}, which is not a valid count (0 to {})",
                u32::MAX
            ),
        )),
        None => Err(parse_error(
            location(),
            format!("expected an integer for {what}, found '{}'", show(tok)),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_strip_crlf_and_count_from_one() {
        let v: Vec<_> = Lines::new(b"a\r\nb\n\nc").collect();
        assert_eq!(
            v,
            vec![
                (1, &b"a"[..]),
                (2, &b"b"[..]),
                (3, &b""[..]),
                (4, &b"c"[..])
            ]
        );
        let t: Vec<_> = tokens(b"  f 1/2/3\t4  ").collect();
        assert_eq!(t, vec![&b"f"[..], &b"1/2/3"[..], &b"4"[..]]);
    }

    #[test]
    fn numbers() {
        assert_eq!(parse_i64(b"123"), Some(123));
        assert_eq!(parse_i64(b"-7"), Some(-7));
        assert_eq!(parse_i64(b"99999999999999999999999"), None);
        assert_eq!(parse_i64(b"1x"), None);
        assert_eq!(parse_f64(b"-1.5e3"), Some(-1500.0));
        assert!(parse_f64(b"nan").unwrap().is_nan());
        let e = finite_f64(b"inf", "x", || "line 3".into()).unwrap_err();
        assert!(e.to_string().contains("line 3"), "{e}");
        assert!(parse_count(b"-1", "count", || "line 1".into()).is_err());
    }

    #[test]
    fn show_escapes_binary_bytes() {
        // The old `show` passed control bytes and lossy UTF-8 straight into messages.
        let s = show(b"OF\x00\x1b[2J\xff");
        assert_eq!(s, "OF\\x00\\x1b[2J\\xff");
        assert!(s.chars().all(|c| c.is_ascii_graphic()));
        assert!(show(&[b'a'; 50]).ends_with('…'));
    }

    #[test]
    fn binary_bytes_are_found() {
        assert_eq!(binary_byte(b"v 1 2 3\r\n\tf 1 2 3\n"), None);
        assert_eq!(binary_byte("# café\n".as_bytes()), None);
        assert_eq!(binary_byte(b"v 1\n\x00x"), Some((4, 0)));
        assert_eq!(binary_byte(b"g K\xf6rper\n"), None);
        assert_eq!(binary_byte(b"ab\x7fcd"), Some((2, 0x7f)));
        assert_eq!(line_column(b"ab\ncd\nef", 6), (3, 1));
        assert_eq!(line_column(b"ab\ncd", 4), (2, 2));
    }
}
