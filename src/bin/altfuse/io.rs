//! Inputs and outputs: each path checked before anything is opened (regular files or `-`, no
//! output an input nor another output), read or written without panicking, every error
//! naming its file.

use altfuse::error::{Error, Result};
use altfuse::logs;
use altfuse::params::Params;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// An input path as given: `-` is standard input, anything else must be a regular file.
#[derive(Debug, Clone)]
pub(crate) enum Input {
    Stdin,
    File { path: PathBuf, id: FileId },
}

/// What makes two paths the same file: device and inode on Unix, the canonical path elsewhere.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct FileId(#[cfg(unix)] (u64, u64), #[cfg(not(unix))] PathBuf);

impl FileId {
    fn of(path: &Path, md: &std::fs::Metadata) -> FileId {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            let _ = path;
            FileId((md.dev(), md.ino()))
        }
        #[cfg(not(unix))]
        {
            let _ = md;
            FileId(std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()))
        }
    }
}

/// What a path that is not a regular file is, in words.
fn kind_of(md: &std::fs::Metadata) -> &'static str {
    let t = md.file_type();
    if t.is_dir() {
        return "a directory";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a named pipe (FIFO)";
        }
        if t.is_char_device() {
            return "a character device";
        }
        if t.is_block_device() {
            return "a block device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

impl Input {
    /// Checks `path` before anything opens it (a FIFO would block `open`, `/dev/zero` would
    /// be read forever): `-`, or a regular file (symbolic links followed).
    pub(crate) fn check(path: &Path) -> Result<Input> {
        if path.as_os_str() == "-" {
            return Ok(Input::Stdin);
        }
        let name = path.display().to_string();
        let md = std::fs::metadata(path)
            .map_err(|e| Error::input(&name, None, None, format!("cannot read: {e}")))?;
        if !md.is_file() {
            return Err(Error::input(
                &name,
                None,
                None,
                format!(
                    "is {}, not a regular file: altfuse reads files (or `-` for standard input)",
                    kind_of(&md)
                ),
            ));
        }
        Ok(Input::File {
            path: path.to_path_buf(),
            id: FileId::of(path, &md),
        })
    }

    pub(crate) fn name(&self) -> String {
        match self {
            Input::Stdin => "<stdin>".into(),
            Input::File { path, .. } => path.display().to_string(),
        }
    }

    pub(crate) fn read(&self) -> Result<Vec<u8>> {
        let cannot =
            |e: std::io::Error| Error::input(self.name(), None, None, format!("cannot read: {e}"));
        match self {
            Input::Stdin => {
                let mut buf = Vec::new();
                std::io::stdin()
                    .lock()
                    .read_to_end(&mut buf)
                    .map_err(cannot)?;
                Ok(buf)
            }
            Input::File { path, .. } => std::fs::read(path).map_err(cannot),
        }
    }
}

/// Checks every input path; `-` may be given once (standard input can be read only once).
pub(crate) fn check_inputs<'a>(paths: impl IntoIterator<Item = &'a PathBuf>) -> Result<Vec<Input>> {
    let inputs = paths
        .into_iter()
        .map(|p| Input::check(p))
        .collect::<Result<Vec<_>>>()?;
    if inputs.iter().filter(|i| matches!(i, Input::Stdin)).count() > 1 {
        return Err(Error::input(
            "<stdin>",
            None,
            None,
            "`-` (standard input) is given more than once",
        ));
    }
    Ok(inputs)
}

/// Where an output goes: standard output (no `--out`, or `--out -`) or a file.
#[derive(Debug, Clone)]
pub(crate) enum Output {
    Stdout,
    File(PathBuf),
}

impl Output {
    pub(crate) fn from(path: Option<&Path>) -> Output {
        match path {
            None => Output::Stdout,
            Some(p) if p.as_os_str() == "-" => Output::Stdout,
            Some(p) => Output::File(p.to_path_buf()),
        }
    }

    pub(crate) fn name(&self) -> String {
        match self {
            Output::Stdout => "<stdout>".into(),
            Output::File(p) => p.display().to_string(),
        }
    }

    /// The file's identity when it exists already.
    fn id(&self) -> Option<FileId> {
        match self {
            Output::Stdout => None,
            Output::File(p) => std::fs::metadata(p).ok().map(|md| FileId::of(p, &md)),
        }
    }

    /// Refuses an output that is one of the inputs (the same file under any name, hard links
    /// included): writing it would destroy the input.
    pub(crate) fn check_not_input(&self, flag: &str, inputs: &[Input]) -> Result<()> {
        let Some(id) = self.id() else { return Ok(()) };
        for i in inputs {
            if let Input::File { id: other, .. } = i {
                if *other == id {
                    return Err(Error::input(
                        self.name(),
                        None,
                        None,
                        format!(
                            "{flag} is the input {}: refusing to overwrite an input",
                            i.name()
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// Writes through `write` into a buffered writer: standard output, or the file (created or
    /// truncated; removed again when writing fails, so no partial file is left). An I/O error
    /// names the output; another error (a non-finite value) is returned as it is.
    pub(crate) fn write_with(
        &self,
        write: impl FnOnce(&mut dyn Write) -> Result<()>,
    ) -> Result<()> {
        let cannot = |e: &std::io::Error| {
            Error::input(self.name(), None, None, format!("cannot write: {e}"))
        };
        match self {
            Output::Stdout => {
                let mut w = Tracked::new(std::io::BufWriter::new(std::io::stdout().lock()));
                let res = write(&mut w).and_then(|()| w.flush().map_err(|e| cannot(&e)));
                w.result(res, cannot)
            }
            Output::File(path) => {
                let file = std::fs::File::create(path).map_err(|e| cannot(&e))?;
                let regular = file.metadata().map(|m| m.is_file()).unwrap_or(false);
                let mut w = Tracked::new(std::io::BufWriter::new(file));
                let res = write(&mut w).and_then(|()| w.flush().map_err(|e| cannot(&e)));
                let res = w.result(res, cannot);
                if res.is_err() && regular {
                    let _ = std::fs::remove_file(path);
                }
                res
            }
        }
    }

    pub(crate) fn write_bytes(&self, bytes: &[u8]) -> Result<()> {
        self.write_with(|w| {
            w.write_all(bytes)
                .map_err(|e| Error::input(self.name(), None, None, format!("cannot write: {e}")))
        })
    }
}

/// A writer that remembers its first I/O error, so that an error coming back through a
/// library writer (the CSV writer wraps it) can be reported as the output's.
struct Tracked<W: Write> {
    inner: W,
    error: Option<std::io::Error>,
}

impl<W: Write> Tracked<W> {
    fn new(inner: W) -> Self {
        Tracked { inner, error: None }
    }

    fn result(&mut self, res: Result<()>, cannot: impl Fn(&std::io::Error) -> Error) -> Result<()> {
        match (&self.error, res) {
            (Some(e), Err(_)) => Err(cannot(e)),
            (_, res) => res,
        }
    }
}

impl<W: Write> Write for Tracked<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.inner.write(buf).inspect_err(|e| {
            if self.error.is_none() {
                self.error = Some(std::io::Error::new(e.kind(), e.to_string()));
            }
        })
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush().inspect_err(|e| {
            if self.error.is_none() {
                self.error = Some(std::io::Error::new(e.kind(), e.to_string()));
            }
        })
    }
}

/// Two outputs must not be one file (the second would overwrite the first); a device such as
/// `/dev/null` may take both.
pub(crate) fn check_distinct(a: (&str, &Output), b: (&str, &Output)) -> Result<()> {
    let device = |p: &Path| std::fs::metadata(p).is_ok_and(|m| !m.is_file());
    let same = match (a.1, b.1) {
        (Output::Stdout, Output::Stdout) => true,
        (Output::File(x), Output::File(_)) if device(x) => false,
        (Output::File(x), Output::File(y)) => {
            x == y || matches!((a.1.id(), b.1.id()), (Some(i), Some(j)) if i == j)
        }
        _ => false,
    };
    if same {
        return Err(Error::input(
            a.1.name(),
            None,
            None,
            format!("{} and {} are the same output", a.0, b.0),
        ));
    }
    Ok(())
}

/// A log file as a stream for [`logs::read_logs_streaming`].
pub(crate) fn open_log(input: &Input) -> Result<logs::LogStream<'static>> {
    let cannot =
        |e: std::io::Error| Error::input(input.name(), None, None, format!("cannot read: {e}"));
    match input {
        Input::Stdin => Ok(logs::LogStream {
            reader: Box::new(std::io::stdin()),
            len: 0,
        }),
        Input::File { path, .. } => {
            let file = std::fs::File::open(path).map_err(cannot)?;
            let len = file.metadata().map_err(cannot)?.len();
            Ok(logs::LogStream {
                reader: Box::new(file),
                len,
            })
        }
    }
}

/// The parameters of `--params` (the paper's without it), validated; an error names the file.
pub(crate) fn load_params(input: Option<&Input>) -> Result<Params> {
    let Some(input) = input else {
        return Ok(Params::default());
    };
    let bytes = input.read()?;
    let text = std::str::from_utf8(&bytes)
        .map_err(|_| Error::input(input.name(), None, None, "is not UTF-8 text"))?;
    let mut p = Params::from_json(text)
        .and_then(|p| p.validate().map(|()| p))
        .map_err(|e| Error::input(input.name(), None, None, e.to_string()))?;
    // The user's values are used as given: the noise is estimated from the log only when the
    // file asks for it (`"fusion": {"noiseFromLog": true}`).
    let asks = serde_json::from_str::<serde_json::Value>(text)
        .ok()
        .and_then(|v| v.pointer("/fusion/noiseFromLog").cloned())
        .is_some();
    if !asks {
        p.fusion.noise_from_log = false;
    }
    Ok(p)
}
