//! stderr: what the tool says besides its output, at most [`NOTE_LIMIT`] lines of one kind.

use std::io::Write;
use std::path::Path;

/// stderr, written without ever panicking: what the tool has to say besides its output
/// (what was recognised, warnings, the fusion summary, metrics), with at most
/// [`NOTE_LIMIT`] lines of one kind (the same text once file names and numbers are set aside),
/// then one line saying how many more there were. The first write error is kept: the run goes
/// on (a `--out` file is still written) and ends with a non-zero exit code.
pub(crate) struct Console {
    names: std::collections::HashSet<String>,
    kinds: std::collections::HashMap<String, (usize, String)>,
    order: Vec<String>,
    pub(crate) failed: Option<std::io::Error>,
}

/// Most lines of one kind the CLI prints on stderr; the rest are counted in one line.
const NOTE_LIMIT: usize = 20;

impl Console {
    pub(crate) fn new() -> Console {
        Console {
            names: Default::default(),
            kinds: Default::default(),
            order: Vec::new(),
            failed: None,
        }
    }

    /// File names (as given and their last component) that make no difference to a line's
    /// kind.
    pub(crate) fn with_names<'a>(mut self, names: impl IntoIterator<Item = &'a str>) -> Console {
        for n in names {
            self.names.insert(n.to_string());
            if let Some(base) = Path::new(n).file_name() {
                self.names.insert(base.to_string_lossy().into_owned());
            }
        }
        self
    }

    /// The kind of a line: its words with input file names replaced and digits collapsed.
    fn kind(&self, line: &str) -> String {
        let mut k = String::with_capacity(line.len());
        for (i, word) in line.split(' ').enumerate() {
            if i > 0 {
                k.push(' ');
            }
            let core = word.trim_matches(|c: char| ":;,()[]`'\"".contains(c));
            if !core.is_empty() && self.names.contains(core) {
                k.push_str("<file>");
                continue;
            }
            let mut digits = false;
            for c in word.chars() {
                if c.is_ascii_digit() {
                    if !digits {
                        k.push('#');
                    }
                    digits = true;
                } else {
                    digits = false;
                    k.push(c);
                }
            }
        }
        k
    }

    pub(crate) fn raw(&mut self, text: &str) {
        if self.failed.is_some() {
            return;
        }
        let mut err = std::io::stderr().lock();
        if let Err(e) = err.write_all(text.as_bytes()).and_then(|()| err.flush()) {
            self.failed = Some(e);
        }
    }

    /// Prints each line of `text`, the first [`NOTE_LIMIT`] of each kind.
    pub(crate) fn lines(&mut self, text: &str) {
        for line in text.lines() {
            let kind = self.kind(line);
            let entry = self
                .kinds
                .entry(kind.clone())
                .or_insert_with(|| (0, line.to_string()));
            entry.0 += 1;
            if entry.0 == NOTE_LIMIT + 1 {
                self.order.push(kind);
            }
            if entry.0 <= NOTE_LIMIT {
                self.raw(&format!("{line}\n"));
            }
        }
    }

    /// One line per kind that went over the limit: how many more there were, and the first.
    pub(crate) fn summarise(&mut self) {
        for kind in std::mem::take(&mut self.order) {
            let Some((n, first)) = self.kinds.get(&kind).cloned() else {
                continue;
            };
            let mut first: String = first.chars().take(100).collect();
            if first.len() < self.kinds[&kind].1.len() {
                first.push('…');
            }
            let text = format!("… and {} more like: {first}\n", grouped(n - NOTE_LIMIT));
            self.raw(&text);
            self.kinds.remove(&kind);
        }
    }
}

/// `5995` as `5 995`.
fn grouped(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i) % 3 == 0 {
            out.push(' ');
        }
        out.push(c);
    }
    out
}
