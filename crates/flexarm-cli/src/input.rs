//! Reading the files a user names, with a size limit: a huge file or a device
//! that never ends (`/dev/zero`) is refused with a clear error instead of
//! filling memory or reading forever.

use anyhow::Context;
use std::io::Read;
use std::path::Path;

/// The bytes of `path` (a `what` file, e.g. "robot file"), at most `limit` of them.
pub fn read_limited(path: &Path, limit: u64, what: &str) -> anyhow::Result<Vec<u8>> {
    let file = std::fs::File::open(path).with_context(|| format!("reading {what} {}", path.display()))?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .with_context(|| format!("reading {what} {}", path.display()))?;
    anyhow::ensure!(
        bytes.len() as u64 <= limit,
        "{what} {} is larger than the limit of {limit} bytes",
        path.display()
    );
    Ok(bytes)
}

/// [`read_limited`] as UTF-8 text.
pub fn read_text_limited(path: &Path, limit: u64, what: &str) -> anyhow::Result<String> {
    String::from_utf8(read_limited(path, limit, what)?)
        .with_context(|| format!("reading {what} {}: not UTF-8 text", path.display()))
}
