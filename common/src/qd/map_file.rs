//! Map files as users have them: gaitmap's binary archive or the reference 45-column text
//! format, told apart by the binary's magic, and the one rule by which every reader (the map
//! server, the adaptation client, the Python package, the tools) opens them.

use super::archive::{Archive, ArchiveError, Elite, BINARY_MAGIC};
use super::cvt::Centroids;
use std::path::Path;
use std::sync::Arc;

/// A map file as found on disk: gaitmap's binary archive, or a map in the reference text format.
#[derive(Clone, Debug)]
pub enum MapFile {
    /// A binary archive, with its centroids.
    Binary(Archive),
    /// A text map (its niches are line numbers until it meets its centroid file).
    Text(TextMap),
}

impl MapFile {
    /// Whether the file at `path` is a binary archive (by its magic, the rest unread): a text
    /// map needs its centroid file for its niche numbers, a binary one carries them.
    pub fn is_binary(path: &Path) -> Result<bool, ArchiveError> {
        use std::io::Read;
        let mut head = Vec::with_capacity(BINARY_MAGIC.len());
        std::fs::File::open(path)
            .and_then(|f| f.take(BINARY_MAGIC.len() as u64).read_to_end(&mut head))
            .map_err(|source| ArchiveError::Io {
                path: path.display().to_string(),
                source,
            })?;
        Ok(head.as_slice() == BINARY_MAGIC)
    }

    /// Reads `path`, telling the formats apart by the binary archive's magic; a text map is
    /// parsed with descriptors of `dim` values.
    pub fn read(path: &Path, dim: usize) -> Result<MapFile, ArchiveError> {
        let label = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|source| ArchiveError::Io {
            path: label.clone(),
            source,
        })?;
        if bytes.starts_with(BINARY_MAGIC) {
            return Archive::from_binary(&bytes, &label).map(MapFile::Binary);
        }
        let text = String::from_utf8(bytes).map_err(|_| ArchiveError::Text {
            path: label.clone(),
            line: 1,
            why: "it is neither a binary archive nor text".into(),
        })?;
        TextMap::parse(&text, dim, &label).map(MapFile::Text)
    }
}

/// A map file opened for use: its elites in an archive numbered by the map's CVT, and whether
/// that CVT is the whole one the map was built on.
#[derive(Clone, Debug)]
pub struct OpenedMap {
    /// The elites, in their niches.
    pub archive: Archive,
    /// False for a text map opened without its centroid file: its niches are then numbered by
    /// line over the centroids its lines name, so a niche number is not the map's CVT number
    /// and the empty niches are unknown.
    pub whole_cvt: bool,
}

impl MapFile {
    /// Opens `path` by the one rule every reader follows: a binary archive carries its CVT; a
    /// text map is numbered by `centroids` (its CVT) when given, else by line over the
    /// centroids its lines name. A text map's descriptors have the centroids' dimension, or
    /// `dim` without them.
    pub fn open(
        path: &Path,
        centroids: Option<Arc<Centroids>>,
        dim: usize,
    ) -> Result<OpenedMap, ArchiveError> {
        let dim = centroids.as_ref().map_or(dim, |c| c.dim);
        Ok(match (MapFile::read(path, dim)?, centroids) {
            (MapFile::Binary(archive), _) => OpenedMap {
                archive,
                whole_cvt: true,
            },
            (MapFile::Text(text), Some(centroids)) => OpenedMap {
                archive: text.into_archive(centroids),
                whole_cvt: true,
            },
            (MapFile::Text(text), None) => OpenedMap {
                archive: text.into_archive_by_line(),
                whole_cvt: false,
            },
        })
    }
}

/// A map file read in the reference text format: its elites (niche indices are line numbers).
#[derive(Clone, Debug, PartialEq)]
pub struct TextMap {
    /// Dimension of the descriptors.
    pub dim: usize,
    /// Genes per genome.
    pub genome_len: usize,
    /// Each elite's niche centroid, as written in the file.
    pub centroids: Vec<Vec<f64>>,
    /// The elites, in file order.
    pub elites: Vec<Elite>,
}

impl TextMap {
    /// Parses the reference text format with `dim`-D descriptors (the genome takes the rest).
    pub fn parse(text: &str, dim: usize, path: &str) -> Result<TextMap, ArchiveError> {
        let mut map = TextMap {
            dim,
            genome_len: 0,
            centroids: Vec::new(),
            elites: Vec::new(),
        };
        let mut columns = None;
        for (n, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let err = |why: String| ArchiveError::Text {
                path: path.to_string(),
                line: n + 1,
                why,
            };
            let values = crate::util::numbers::parse_line(line).map_err(|e| err(e.to_string()))?;
            match columns {
                None if values.len() <= 1 + 2 * dim => {
                    return Err(err(format!(
                        "{} columns: expected performance, {dim} + {dim} coordinates and a genome",
                        values.len()
                    )))
                }
                None => columns = Some(values.len()),
                Some(c) if c != values.len() => {
                    return Err(err(format!(
                        "{} columns where the first line has {c}",
                        values.len()
                    )))
                }
                _ => {}
            }
            if values.iter().any(|v| !v.is_finite()) {
                return Err(err("a value is not finite".into()));
            }
            map.centroids.push(values[1..1 + dim].to_vec());
            map.elites.push(Elite {
                niche: map.elites.len(),
                performance: values[0],
                descriptor: values[1 + dim..1 + 2 * dim].to_vec(),
                genome: values[1 + 2 * dim..].to_vec(),
            });
        }
        map.genome_len = columns.map_or(0, |c| c - 1 - 2 * dim);
        Ok(map)
    }

    /// Reads a reference text map file.
    pub fn load(path: &Path, dim: usize) -> Result<TextMap, ArchiveError> {
        let text = std::fs::read_to_string(path).map_err(|source| ArchiveError::Io {
            path: path.display().to_string(),
            source,
        })?;
        TextMap::parse(&text, dim, &path.display().to_string())
    }

    /// The archive these elites form over `centroids` (each goes to the niche of its centroid
    /// column, so a map loads into the CVT it was built on exactly).
    pub fn into_archive(self, centroids: Arc<Centroids>) -> Archive {
        let mut archive = Archive::new(centroids, self.genome_len);
        for (elite, centroid) in self.elites.iter().zip(&self.centroids) {
            let niche = archive.centroids().niche_of(centroid);
            archive.insert_in(niche, &elite.genome, elite.performance, &elite.descriptor);
        }
        archive
    }

    /// The archive these elites form over the centroids their lines name, niche `i` being
    /// line `i` (a text map without its centroid file).
    pub fn into_archive_by_line(self) -> Archive {
        let flat: Vec<f64> = self.centroids.concat();
        let mut archive = Archive::new(Arc::new(Centroids::new(flat, self.dim)), self.genome_len);
        for (niche, elite) in self.elites.iter().enumerate() {
            archive.insert_in(niche, &elite.genome, elite.performance, &elite.descriptor);
        }
        archive
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_a_map_as_the_papers_code_writes_it() {
        // pymap_elites writes str(x) + ' ' per value: Python reprs, a trailing space, 45 columns.
        let text = include_str!("../../tests/data/pymap_elites_archive.dat");
        let map = TextMap::parse(text, 6, "fixture").unwrap();
        assert_eq!((map.elites.len(), map.genome_len), (3, 32));
        assert_eq!(map.elites[0].performance, 1.4158431202173233);
        assert_eq!(map.centroids[1][0], 0.5012239512334509);
        assert_eq!(map.elites[2].descriptor[5], 1e-05);
        assert_eq!(map.elites[2].genome[31], 0.9999999999999999);
    }

    #[test]
    fn text_errors_name_the_line() {
        let err = TextMap::parse("1 0.5 0.5 0.5 0.5 0.1\n1 0.5\n", 2, "m.dat").unwrap_err();
        assert_eq!(
            err.to_string(),
            "archive m.dat, line 2: 2 columns where the first line has 6"
        );
    }

    #[test]
    fn a_text_map_without_its_centroids_is_numbered_by_line_and_says_so() {
        let dir = std::env::temp_dir().join(format!("gaitmap-map-file-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("map.dat");
        // Two elites whose centroids are, in the map's CVT of three, niches 2 and 0.
        std::fs::write(&path, "1.5 0.9 0.9 0.8 0.8 0.3\n0.5 0.1 0.1 0.2 0.2 0.7\n").unwrap();
        let cvt = Arc::new(Centroids::new(vec![0.1, 0.1, 0.5, 0.5, 0.9, 0.9], 2));

        let by_line = MapFile::open(&path, None, 2).unwrap();
        assert!(!by_line.whole_cvt);
        assert_eq!(by_line.archive.filled(), &[0, 1]);
        assert_eq!(by_line.archive.elite(0).unwrap().performance, 1.5);

        let numbered = MapFile::open(&path, Some(cvt), 2).unwrap();
        assert!(numbered.whole_cvt);
        assert_eq!(numbered.archive.niches(), 3);
        assert_eq!(numbered.archive.elite(2).unwrap().performance, 1.5);
        assert_eq!(numbered.archive.elite(0).unwrap().genome, vec![0.7]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
