//! Centroid files: the reference `centroids_{k}_{dim}.dat` text format, and a cache whose file
//! name carries every parameter that changes the result.

use super::centroids::Centroids;
use super::kmeans::{CvtParams, CvtProgress};
use crate::util::files::write_atomic;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Why a centroid file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CentroidError {
    /// The file cannot be read.
    #[error("cannot read the centroid file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A line is not a centroid of the file's dimension.
    #[error("centroid file {path}, line {line}: {why}")]
    Format {
        /// The file.
        path: String,
        /// The line, from 1.
        line: usize,
        /// What is wrong with it.
        why: String,
    },
}

impl Centroids {
    /// The reference text format: one centroid per line, values separated by spaces.
    pub fn to_text(&self) -> String {
        let mut out = String::with_capacity(self.len() * self.dim * 20);
        for i in 0..self.len() {
            for v in self.centroid(i) {
                let _ = write!(out, "{v} ");
            }
            out.push('\n');
        }
        out
    }

    /// Parses the reference text format (any whitespace between values; every line `dim` values).
    pub fn parse(text: &str, path: &str) -> Result<Centroids, CentroidError> {
        let mut flat = Vec::new();
        let mut dim = None;
        for (n, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let format = |why: String| CentroidError::Format {
                path: path.to_string(),
                line: n + 1,
                why,
            };
            let values =
                crate::util::numbers::parse_line(line).map_err(|e| format(e.to_string()))?;
            if values.iter().any(|v| !v.is_finite()) {
                return Err(format("a value is not finite".into()));
            }
            match dim {
                None => dim = Some(values.len()),
                Some(d) if d != values.len() => {
                    return Err(format(format!(
                        "{} values where the first line has {d}",
                        values.len()
                    )))
                }
                _ => {}
            }
            flat.extend(values);
        }
        let dim = dim.ok_or_else(|| CentroidError::Format {
            path: path.to_string(),
            line: 0,
            why: "no centroids".into(),
        })?;
        Ok(Centroids::new(flat, dim))
    }

    /// Reads a centroid file in the reference format.
    pub fn load(path: &Path) -> Result<Centroids, CentroidError> {
        let text = std::fs::read_to_string(path).map_err(|source| CentroidError::Io {
            path: path.display().to_string(),
            source,
        })?;
        Centroids::parse(&text, &path.display().to_string())
    }

    /// Writes the reference format atomically.
    pub fn save(&self, path: &Path) -> std::io::Result<()> {
        write_atomic(path, self.to_text().as_bytes())
    }

    /// Loads `params`' centroids from the cache directory, or computes and stores them there.
    pub fn cached(
        params: CvtParams,
        cache: &Path,
        threads: usize,
        progress: &mut dyn FnMut(CvtProgress),
    ) -> Result<Centroids, CentroidError> {
        let path = cache_path(cache, params);
        if path.exists() {
            let centroids = Centroids::load(&path)?;
            if centroids.len() == params.k && centroids.dim == params.dim {
                return Ok(centroids);
            }
        }
        let centroids = Centroids::compute(params, threads, progress);
        let io = |source| CentroidError::Io {
            path: path.display().to_string(),
            source,
        };
        std::fs::create_dir_all(cache).map_err(io)?;
        centroids.save(&path).map_err(io)?;
        Ok(centroids)
    }
}

/// The reference file name, `centroids_{k}_{dim}.dat`.
pub fn reference_file_name(k: usize, dim: usize) -> String {
    format!("centroids_{k}_{dim}.dat")
}

/// The cache file of `params`: every parameter that changes the centroids is in the name.
pub fn cache_path(cache: &Path, params: CvtParams) -> PathBuf {
    let CvtParams {
        k,
        dim,
        samples,
        seed,
    } = params;
    cache.join(format!("centroids_{k}_{dim}_n{samples}_seed{seed}.dat"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_format_round_trips_exactly_and_reads_python_output() {
        let c = Centroids::compute(
            CvtParams {
                k: 20,
                dim: 6,
                samples: 2000,
                seed: 1,
            },
            2,
            &mut |_| {},
        );
        let back = Centroids::parse(&c.to_text(), "x").unwrap();
        assert_eq!(back.len(), 20);
        for i in 0..20 {
            assert_eq!(back.centroid(i), c.centroid(i));
        }
        // numpy/pymap_elites style: trailing spaces and exponents.
        let python = "0.5 1e-05 0.25 \n0.125 0.75 1.0 \n";
        let p = Centroids::parse(python, "py").unwrap();
        assert_eq!((p.len(), p.dim), (2, 3));
        assert_eq!(p.centroid(0), &[0.5, 1e-05, 0.25]);
    }

    #[test]
    fn malformed_files_name_the_line() {
        let err = Centroids::parse("0.1 0.2\n0.3\n", "c.dat").unwrap_err();
        assert_eq!(
            err.to_string(),
            "centroid file c.dat, line 2: 1 values where the first line has 2"
        );
        let err = Centroids::parse("0.1 x\n", "c.dat").unwrap_err();
        assert_eq!(
            err.to_string(),
            "centroid file c.dat, line 1: \"x\" is not a number"
        );
    }

    #[test]
    fn the_cache_key_separates_sample_counts_and_seeds() {
        let dir = std::env::temp_dir().join(format!("gaitmap-cvt-cache-{}", std::process::id()));
        let params = CvtParams {
            k: 10,
            dim: 2,
            samples: 1000,
            seed: 3,
        };
        let a = Centroids::cached(params, &dir, 2, &mut |_| {}).unwrap();
        assert!(cache_path(&dir, params).exists());
        let again = Centroids::cached(params, &dir, 2, &mut |_| panic!("must come from the cache"))
            .unwrap();
        assert_eq!(a.to_text(), again.to_text());
        let b = Centroids::cached(
            CvtParams {
                samples: 2000,
                ..params
            },
            &dir,
            2,
            &mut |_| {},
        )
        .unwrap();
        assert_ne!(a.to_text(), b.to_text());
        assert_ne!(
            cache_path(&dir, params),
            cache_path(&dir, CvtParams { seed: 4, ..params })
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
