//! CSV output through the `csv` crate: a header row (names carry their
//! units, `speed_kmh`, `roll_deg`), then one record per row; fields are
//! quoted only where RFC 4180 needs it (a separator, quote or line break
//! inside), quotes inside doubled. Numbers are formatted by the caller —
//! full precision (`{}` or `{:e}`: the shortest text that reads back to the
//! same `f64`).

/// A CSV document from a header and rows of already formatted fields.
pub fn document<R, F>(header: &[&str], rows: R) -> String
where
    R: IntoIterator<Item = Vec<F>>,
    F: AsRef<[u8]>,
{
    // Into memory, with records of any length allowed: nothing can fail.
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .flexible(true)
        .from_writer(Vec::new());
    let _ = w.write_record(header);
    for row in rows {
        let _ = w.write_record(&row);
    }
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// Quoting only where needed, quotes doubled, and the document reads
    /// back field for field.
    #[test]
    fn fields_round_trip_through_the_csv_reader() {
        let rows = vec![
            vec!["plain".to_string(), "1.5".into(), "a,b".into()],
            vec!["say \"hi\"".into(), "-2e-7".into(), "line\nbreak".into()],
        ];
        let doc = document(&["name", "x_m", "note"], rows.clone());
        assert!(
            doc.starts_with("name,x_m,note\nplain,1.5,\"a,b\"\n"),
            "{doc}"
        );
        let mut r = csv::ReaderBuilder::new().from_reader(doc.as_bytes());
        let back: Vec<Vec<String>> = r
            .records()
            .map(|rec| rec.unwrap().iter().map(str::to_string).collect())
            .collect();
        assert_eq!(back, rows);
    }
}
