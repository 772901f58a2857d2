//! The sample time a controller file states in its comments (`… T = 0.04 s`), which the `.m`
//! files servolab writes carry on their coefficients line, so a controller designed at one rate
//! is never run at another.

/// The sample time in seconds stated in a `%` comment of a controller file as `T = <number> s`
/// (the last such statement wins), or `None` if no comment states one.
///
/// ```
/// use servolab::design::stated_time::stated_sample_time_s;
/// let text = "% lead compensator coefficients: D(z) = K (z + b)/(z + a), T = 0.02 s\na = -0.5;";
/// assert_eq!(stated_sample_time_s(text), Some(0.02));
/// assert_eq!(stated_sample_time_s("a = 1;"), None);
/// ```
pub fn stated_sample_time_s(text: &str) -> Option<f64> {
    let mut found = None;
    for line in text.lines() {
        let Some((_, comment)) = line.split_once('%') else {
            continue;
        };
        let mut rest = comment;
        while let Some(i) = rest.find("T =") {
            let after = rest[i + 3..].trim_start();
            let number: String = after
                .chars()
                .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+'))
                .collect();
            let unit_follows = after[number.len()..].trim_start().starts_with('s');
            if let (Ok(t), true) = (number.parse::<f64>(), unit_follows)
                && t.is_finite()
                && t > 0.0
            {
                found = Some(t);
            }
            rest = &rest[i + 3..];
        }
    }
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What the writer states is what the reader finds, for the brief's T and another.
    #[test]
    fn the_writers_statement_is_read_back() {
        let lead = crate::brief::default_lead();
        for t in [0.04, 0.02, 1.0 / 30.0] {
            let text = crate::export::controller_files::MFile::new(lead, Some(1.0)).to_text(t);
            assert_eq!(stated_sample_time_s(&text), Some(t), "{text}");
        }
        assert_eq!(
            stated_sample_time_s("% T = 0 s\n% T = -1 s\n% T = x s"),
            None
        );
        assert_eq!(stated_sample_time_s("a = 1; % T = 0.05 s"), Some(0.05));
    }
}
