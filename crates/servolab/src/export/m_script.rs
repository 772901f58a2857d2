//! Splitting a MATLAB script into comments and statements, without executing anything.
//!
//! The controller-file reader ([`super::controller_files::MFile::parse`]) needs only the
//! statements (`name = number`, `disp('…')`) and the comments of a script, but must read the
//! layouts MATLAB accepts: `%` comments, `%{ … %}` block comments (the markers alone on their
//! lines, nestable), `...` continuations (the rest of the line is a comment and the statement
//! goes on), single- and double-quoted strings (`''` and `""` escape a quote; a `'` after a
//! name, number or closing bracket is a transpose), and statements separated by `;`, `,` or the
//! end of a line. `#` outside a string or comment is refused: it starts a comment only in Octave,
//! and MATLAB rejects the file. The output is text; what a statement means is the reader's job.

/// One piece of a script, with the line it starts on (1-based).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum Piece {
    /// A comment's text, without its `%` and trimmed (one per line of a block comment).
    Comment { line: usize, text: String },
    /// A statement, trimmed, continuations joined by a space.
    Statement { line: usize, text: String },
}

/// Why a script cannot be split.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct ScriptError {
    /// The line, 1-based.
    pub line: usize,
    /// What is wrong and what to do.
    pub reason: String,
}

/// The pieces of `text` in order.
pub(crate) fn split_script(text: &str) -> Result<Vec<Piece>, ScriptError> {
    let mut splitter = Splitter::default();
    let mut block_depth = 0usize;
    let mut block_start = 0usize;
    for (index, raw) in text.lines().enumerate() {
        let line = index + 1;
        let marker = raw.trim();
        if marker == "%{" && splitter.current.is_empty() {
            if block_depth == 0 {
                block_start = line;
            }
            block_depth += 1;
            continue;
        }
        if block_depth > 0 {
            if marker == "%}" {
                block_depth -= 1;
            } else {
                splitter.comment(line, marker);
            }
            continue;
        }
        splitter.line(line, raw)?;
    }
    if block_depth > 0 {
        return Err(ScriptError {
            line: block_start,
            reason: "a block comment opened with '%{' is never closed; end it with '%}' alone on \
                     a line"
                .into(),
        });
    }
    if splitter.continued {
        return Err(ScriptError {
            line: splitter.start,
            reason: "the file ends inside a statement continued with '...'".into(),
        });
    }
    splitter.finish();
    Ok(splitter.pieces)
}

#[derive(Default)]
struct Splitter {
    pieces: Vec<Piece>,
    current: String,
    start: usize,
    continued: bool,
}

impl Splitter {
    fn comment(&mut self, line: usize, text: &str) {
        self.pieces.push(Piece::Comment {
            line,
            text: text.trim().to_string(),
        });
    }

    fn finish(&mut self) {
        let text = self.current.trim();
        if !text.is_empty() {
            self.pieces.push(Piece::Statement {
                line: self.start,
                text: text.to_string(),
            });
        }
        self.current.clear();
    }

    fn push(&mut self, line: usize, c: char) {
        if self.current.trim().is_empty() {
            self.start = line;
        }
        self.current.push(c);
    }

    /// One physical line outside block comments.
    fn line(&mut self, line: usize, raw: &str) -> Result<(), ScriptError> {
        self.continued = false;
        let chars: Vec<(usize, char)> = raw.char_indices().collect();
        let mut i = 0;
        while i < chars.len() {
            let (at, c) = chars[i];
            match c {
                '%' => {
                    self.comment(line, &raw[at + 1..]);
                    break;
                }
                '#' => {
                    return Err(ScriptError {
                        line,
                        reason: "'#' starts a comment only in Octave and MATLAB rejects it; \
                                 write comments with '%'"
                            .into(),
                    });
                }
                '.' if raw[at..].starts_with("...") => {
                    let rest = raw[at + 3..].trim();
                    if !rest.is_empty() {
                        self.comment(line, rest);
                    }
                    self.continued = true;
                    self.push(line, ' ');
                    return Ok(());
                }
                ';' | ',' => self.finish(),
                '"' => i = self.string(line, &chars, i, '"')?,
                '\'' if !self.is_transpose() => i = self.string(line, &chars, i, '\'')?,
                _ => self.push(line, c),
            }
            i += 1;
        }
        self.finish();
        Ok(())
    }

    /// A `'` right after a name, a number, a closing bracket or a quote is MATLAB's transpose.
    fn is_transpose(&self) -> bool {
        self.current
            .chars()
            .next_back()
            .is_some_and(|p| p.is_alphanumeric() || matches!(p, '_' | ')' | ']' | '}' | '.' | '\''))
    }

    /// Copies the string starting at `chars[open]` into the statement; returns the index of its
    /// closing quote. A doubled quote is an escaped quote.
    fn string(
        &mut self,
        line: usize,
        chars: &[(usize, char)],
        open: usize,
        quote: char,
    ) -> Result<usize, ScriptError> {
        self.push(line, quote);
        let mut i = open + 1;
        while i < chars.len() {
            let c = chars[i].1;
            self.push(line, c);
            if c == quote {
                if chars.get(i + 1).is_some_and(|&(_, n)| n == quote) {
                    self.push(line, quote);
                    i += 2;
                    continue;
                }
                return Ok(i);
            }
            i += 1;
        }
        Err(ScriptError {
            line,
            reason: format!("a string opened with {quote} is not closed on its line"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn statements(text: &str) -> Vec<String> {
        split_script(text)
            .unwrap()
            .into_iter()
            .filter_map(|p| match p {
                Piece::Statement { text, .. } => Some(text),
                Piece::Comment { .. } => None,
            })
            .collect()
    }

    #[test]
    fn reads_matlab_layouts() {
        let text = "%{\nblock; a = 1\n  %{\n nested\n  %}\n%}\nK = ...  gain\n  0.02; b = -0.9, \
                    disp(\"rms error = 3 counts\")\ns = 'it''s; % not a comment';\n";
        assert_eq!(
            statements(text),
            [
                "K =    0.02",
                "b = -0.9",
                "disp(\"rms error = 3 counts\")",
                "s = 'it''s; % not a comment'"
            ]
        );
        let pieces = split_script(text).unwrap();
        assert_eq!(
            pieces[0],
            Piece::Comment {
                line: 2,
                text: "block; a = 1".into()
            }
        );
        assert!(pieces.contains(&Piece::Comment {
            line: 7,
            text: "gain".into()
        }));
        // A transpose is not a string.
        assert_eq!(statements("x = y';"), ["x = y'"]);
    }

    #[test]
    fn refuses_octave_comments_and_open_constructs() {
        for (text, line, needle) in [
            ("a = 1; # octave\n", 1, "only in Octave"),
            ("a = 1;\n%{\nb = 2;\n", 2, "never closed"),
            ("a = ...\n", 1, "inside a statement"),
            ("s = 'open;\n", 1, "not closed"),
        ] {
            let err = split_script(text).unwrap_err();
            assert_eq!(err.line, line, "{text}");
            assert!(err.reason.contains(needle), "{text}: {}", err.reason);
        }
        // Inside strings and comments '#' is text.
        assert_eq!(statements("s = '#'; % #\n"), ["s = '#'"]);
    }
}
