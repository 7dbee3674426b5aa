//! Worksheets kept as CSV, the way Minitab users keep one
//! (`run,A,B,C,D,E,torque,radius`): split into cells with the `csv` crate —
//! UTF-8 BOM, CRLF, quoted fields, `#` comment lines, blank lines, and a
//! `,`, `;` or tab separator (detected from the header line, or given) —
//! for [`trike_taguchi::worksheet::read`], which decides what the cells
//! mean. The file format stays here; the rules live in the library.

use std::path::Path;
use trike_taguchi::TaguchiError;
use trike_taguchi::worksheet::{Sheet, SheetRow};

/// Splits worksheet text into cells: a UTF-8 BOM is dropped, `#` lines
/// and blank rows are skipped, fields are trimmed, quotes follow RFC 4180.
/// `delimiter` `None` detects `,`, `;` or tab from the first non-comment
/// line (the most frequent outside quotes; `,` on a tie). Returns the
/// sheet and the separator used. Messages start with `path:line:`.
pub fn parse_sheet(text: &str, path: &Path, delimiter: Option<u8>) -> Result<(Sheet, u8), String> {
    let p = path.display();
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let delim = delimiter.unwrap_or_else(|| detect_delimiter(text));
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .delimiter(delim)
        .flexible(true)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let mut header: Option<(usize, Vec<String>)> = None;
    let mut rows = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| match e.position() {
            Some(pos) => format!("{p}:{}: {e}", pos.line()),
            None => format!("{p}: {e}"),
        })?;
        let line = rec
            .position()
            .map_or(0, |pos| record_line(text, pos.byte() as usize));
        let cells: Vec<String> = rec.iter().map(str::to_string).collect();
        if cells.iter().all(String::is_empty) {
            continue;
        }
        if header.is_none() {
            header = Some((line, cells));
        } else {
            rows.push(SheetRow { line, cells });
        }
    }
    let (header_line, header) =
        header.ok_or_else(|| format!("{p}: empty file (expected a header row of column names)"))?;
    Ok((
        Sheet {
            header_line,
            header,
            rows,
        },
        delim,
    ))
}

/// Line (1-based) of the record whose position the `csv` reader reports
/// as byte `start`. The reader's own line count and start byte can point
/// at the terminator before the record (after CRLF) or at comment and
/// blank lines skipped before it, so this steps over those first.
fn record_line(text: &str, start: usize) -> usize {
    let b = text.as_bytes();
    let mut i = start.min(b.len());
    loop {
        match b.get(i) {
            Some(b'\r' | b'\n') => i += 1,
            Some(b'#') if i == 0 || b[i - 1] == b'\n' => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            _ => break,
        }
    }
    1 + b[..i].iter().filter(|&&c| c == b'\n').count()
}

/// The most frequent of `,`, `;` and tab outside quotes on the first line
/// that is not blank or a comment (`,` when none or tied).
pub(crate) fn detect_delimiter(text: &str) -> u8 {
    let line = text
        .lines()
        .map(str::trim)
        .find(|l| !l.is_empty() && !l.starts_with('#'))
        .unwrap_or("");
    let mut counts = [0usize; 3];
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => counts[0] += 1,
            ';' if !quoted => counts[1] += 1,
            '\t' if !quoted => counts[2] += 1,
            _ => {}
        }
    }
    let best = (0..3).max_by_key(|&i| (counts[i], 3 - i)).unwrap_or(0);
    if counts[best] == 0 {
        b','
    } else {
        [b',', b';', b'\t'][best]
    }
}

/// The separator as printed in messages.
pub fn delimiter_name(d: u8) -> &'static str {
    match d {
        b';' => "`;`",
        b'\t' => "tab",
        b'|' => "`|`",
        _ => "`,`",
    }
}

/// A worksheet error as `path:line: column `X`: message`.
pub fn sheet_message(path: &Path, e: &TaguchiError) -> String {
    match e {
        TaguchiError::Worksheet {
            line: Some(l),
            column,
            message,
        } => {
            let col = column
                .as_deref()
                .map_or(String::new(), |c| format!(" column `{c}`:"));
            format!("{}:{l}:{col} {message}", path.display())
        }
        e => format!("{}: {e}", path.display()),
    }
}
