//! One fuzz input: a main file and the files beside it (a `.gltf` and its `.bin`, a scene and its
//! `--set` lines, a shader and its imports), and the one-file format crash inputs are kept in.

use std::io;
use std::path::Path;

/// The first line of a stored multi-file input.
const MAGIC: &[u8] = b"KILN-FUZZ-INPUT 1\n";

#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FuzzInput {
    /// `(name, bytes)`; the first is the file the target loads. Names are plain file names.
    pub files: Vec<(String, Vec<u8>)>,
}

/// `name` as a plain file name, so that no input writes outside its folder.
fn plain_name(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') { c } else { '_' })
        .take(64)
        .collect();
    match clean.trim_start_matches('.') {
        "" => "file".into(),
        s => s.to_string(),
    }
}

impl FuzzInput {
    pub fn single(name: &str, bytes: Vec<u8>) -> Self {
        FuzzInput { files: vec![(plain_name(name), bytes)] }
    }

    pub fn main(&self) -> (&str, &[u8]) {
        self.files.first().map(|(n, b)| (n.as_str(), b.as_slice())).unwrap_or(("", &[]))
    }

    /// The file called `name`, if the input has one.
    pub fn file(&self, name: &str) -> Option<&[u8]> {
        self.files.iter().find(|(n, _)| n == name).map(|(_, b)| b.as_slice())
    }

    pub fn len(&self) -> usize {
        self.files.iter().map(|(n, b)| n.len() + b.len()).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The stored form: `MAGIC`, then for each file its name, its length and its bytes, each on
    /// a line of its own.
    pub fn encode(&self) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        for (name, bytes) in &self.files {
            out.extend_from_slice(format!("{name}\n{}\n", bytes.len()).as_bytes());
            out.extend_from_slice(bytes);
            out.push(b'\n');
        }
        out
    }

    /// Reads the stored form; bytes that are not in it are one file called `default_name`, so a
    /// plain `.glb` or `.toml` is an input as it stands.
    pub fn decode(bytes: &[u8], default_name: &str) -> Self {
        let Some(mut rest) = bytes.strip_prefix(MAGIC) else {
            return Self::single(default_name, bytes.to_vec());
        };
        let mut files = Vec::new();
        let line = |rest: &mut &[u8]| -> Option<String> {
            let end = rest.iter().position(|&b| b == b'\n')?;
            let text = String::from_utf8_lossy(&rest[..end]).into_owned();
            *rest = &rest[end + 1..];
            Some(text)
        };
        while !rest.is_empty() {
            let (Some(name), Some(len)) = (line(&mut rest), line(&mut rest)) else { break };
            let Ok(len) = len.trim().parse::<usize>() else { break };
            let len = len.min(rest.len());
            files.push((plain_name(&name), rest[..len].to_vec()));
            rest = rest.get(len + 1..).unwrap_or(&[]);
        }
        if files.is_empty() {
            return Self::single(default_name, Vec::new());
        }
        FuzzInput { files }
    }

    /// A stable name for the stored input: the hash of its stored form.
    pub fn id(&self) -> String {
        format!("{:016x}", crate::shaders::content_hash(&self.encode()))
    }

    /// Writes every file into `dir` (which holds nothing else the target reads), first removing
    /// the files a previous input left there.
    pub fn write_into(&self, dir: &Path, previous: &mut Vec<String>) -> io::Result<()> {
        for name in previous.drain(..) {
            let _ = std::fs::remove_file(dir.join(name));
        }
        // Scratch copies in the harness's own folder, rewritten for every input: a plain write,
        // since a flush to disk per input would cut the rate many times over.
        for (name, bytes) in &self.files {
            std::fs::write(dir.join(name), bytes)?;
            previous.push(name.clone());
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stored_form_round_trips_every_file() {
        let input = FuzzInput {
            files: vec![("model.gltf".into(), b"{\n}\n".to_vec()), ("model.bin".into(), vec![0, 10, 255, b'\n'])],
        };
        assert_eq!(FuzzInput::decode(&input.encode(), "x"), input);
    }

    #[test]
    fn a_plain_file_is_one_input_and_names_stay_inside_the_folder() {
        assert_eq!(FuzzInput::decode(b"glTF....", "model.glb").files, vec![("model.glb".into(), b"glTF....".to_vec())]);
        assert_eq!(FuzzInput::single("../../etc/passwd", vec![]).files[0].0, "_.._etc_passwd");
        assert_eq!(FuzzInput::single("..", vec![]).files[0].0, "file");
    }
}
