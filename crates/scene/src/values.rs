//! Small parsers for numbers in attribute strings ("1, 2, 3", "1 2 3").

/// Parses a list of numbers separated by commas and/or white space.
pub(crate) fn parse_numbers(s: &str) -> Option<Vec<f64>> {
    s.split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse::<f64>().ok())
        .collect()
}
