//! Small text helpers shared by the readers: lines of TOML spans, one-line
//! messages, key suggestions.

/// Fold a message onto one line: line breaks and runs of whitespace become one space.
pub fn one_line(msg: &str) -> String {
    msg.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// 1-based line of byte `offset` in `text` (for errors from TOML spans).
pub(crate) fn line_of(text: &str, offset: usize) -> usize {
    let end = offset.min(text.len());
    text.as_bytes()[..end]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
        + 1
}

/// Edit distance, for suggesting a key.
pub(crate) fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// `` (did you mean `x`?)`` for the known key nearest to `key` (lowercased)
/// within two edits, else nothing. Ties go to the first known key in
/// lexicographic order.
pub(crate) fn suggestion<'a>(key: &str, known: impl IntoIterator<Item = &'a str>) -> String {
    let key = key.to_ascii_lowercase();
    let known: Vec<&str> = known.into_iter().collect();
    // A key without its unit or with a unit too many (`mass` for `mass_kg`,
    // `roll_axis_slope_per_m` for `roll_axis_slope`): the shortest such.
    let stem = known
        .iter()
        .filter(|k| {
            k.strip_prefix(key.as_str())
                .is_some_and(|rest| rest.starts_with('_'))
                || key
                    .strip_prefix(**k)
                    .is_some_and(|rest| rest.starts_with('_'))
        })
        .min_by_key(|k| (k.len(), **k));
    if let Some(k) = stem {
        return format!(" (did you mean `{k}`?)");
    }
    match known.iter().map(|k| (levenshtein(&key, k), *k)).min() {
        Some((d, k)) if d <= 2 => format!(" (did you mean `{k}`?)"),
        _ => String::new(),
    }
}

#[cfg(test)]
mod unit_tests {
    use super::*;

    #[test]
    fn edit_distance_and_suggestions() {
        assert_eq!(levenshtein("kitten", "sitting"), 3);
        assert_eq!(levenshtein("", "abc"), 3);
        assert_eq!(
            suggestion("Speed_kmh", ["speeds_kmh", "seed"]),
            " (did you mean `speeds_kmh`?)"
        );
        assert_eq!(suggestion("wheelbase", ["m_s", "k_f"]), "");
        // A key without its unit, or with one too many.
        let keys = [
            "mass_kg",
            "cornering_coefficient_per_rad",
            "roll_axis_slope",
            "tyres_per_side",
        ];
        for (typed, meant) in [
            ("mass", "mass_kg"),
            ("cornering_coefficient", "cornering_coefficient_per_rad"),
            ("roll_axis_slope_per_m", "roll_axis_slope"),
            ("tyres", "tyres_per_side"),
        ] {
            assert_eq!(
                suggestion(typed, keys),
                format!(" (did you mean `{meant}`?)")
            );
        }
    }

    #[test]
    fn lines_and_folding() {
        assert_eq!(line_of("a\nb\nc", 0), 1);
        assert_eq!(line_of("a\nb\nc", 2), 2);
        assert_eq!(line_of("a\nb\nc", 99), 3);
        assert_eq!(one_line(" a\n  b\tc "), "a b c");
    }
}
