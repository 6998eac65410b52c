//! `Cluster`: the same `evaluate` as in-process, walked on a gaitmap cluster (a master started
//! with `gaitmap-master backend` and its workers) through the batch service. A large batch goes
//! out as several calls at once, so every worker stays busy; the results come back in order.

use crate::arrays::{self, value_error, Floats2};
use crate::evaluations::{checked_walk, evaluations, Evaluations};
use gaitmap_common::hexapod::genome::GENOME_LEN;
use gaitmap_common::sim::walk::Walks;
use gaitmap_common::sim::OUTCOMES;
use gaitmap_proto as pb;
use gaitmap_proto::token::Token;
use gaitmap_proto::{Authorized, ClientAccess, MAX_GENOMES_PER_BATCH};
use pyo3::exceptions::{PyConnectionError, PyPermissionError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;

type Client = pb::batches_client::BatchesClient<Authorized>;

/// How long a wait for a batch runs before Python may handle a signal.
const POLL: std::time::Duration = std::time::Duration::from_millis(100);

/// A gaitmap master serving evaluations, and the runtime its calls run on.
#[pyclass(module = "gaitmap._gaitmap", frozen)]
pub struct Cluster {
    url: String,
    client: Client,
    runtime: tokio::runtime::Runtime,
}

/// A failed call as the Python exception that fits it, with the master's message.
fn call_error(url: &str, status: tonic::Status) -> PyErr {
    let message = status.message().to_string();
    match status.code() {
        tonic::Code::InvalidArgument => PyValueError::new_err(message),
        tonic::Code::Unauthenticated | tonic::Code::PermissionDenied => {
            PyPermissionError::new_err(message)
        }
        tonic::Code::Unavailable => {
            PyConnectionError::new_err(format!("the master at {url}: {message}"))
        }
        _ => PyRuntimeError::new_err(format!("the master at {url}: {message}")),
    }
}

#[pymethods]
impl Cluster {
    /// Connects to the master at `url` (`http://host:port`, or `https://` with `tls_ca`). The
    /// token is `token`, else the contents of `token_file`, else `GAITMAP_TOKEN`, else none.
    #[new]
    #[pyo3(signature = (url, *, token = None, token_file = None, tls_ca = None))]
    fn new(
        py: Python<'_>,
        url: String,
        token: Option<String>,
        token_file: Option<PathBuf>,
        tls_ca: Option<PathBuf>,
    ) -> PyResult<Cluster> {
        let access = match (token, token_file) {
            (Some(_), Some(_)) => {
                return Err(PyValueError::new_err(
                    "give the token or a token file, not both",
                ))
            }
            (Some(text), None) => {
                let token = Token::new(&text).map_err(value_error)?;
                ClientAccess::new(Some(token), tls_ca.as_deref())
            }
            (None, file) => ClientAccess::load(file.as_deref(), tls_ca.as_deref()),
        }
        .map_err(value_error)?;
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .enable_all()
            .build()
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start a runtime: {e}")))?;
        let client = py
            .detach(|| runtime.block_on(access.batches_client(&url)))
            .map_err(|e| PyConnectionError::new_err(e.to_string()))?;
        Ok(Cluster {
            url,
            client,
            runtime,
        })
    }

    /// Walks an `(n, 32)` array of genomes on the cluster's workers, as `gaitmap.evaluate`
    /// does in-process (the same bits): the map-building evaluation without failed legs, the
    /// damaged robot with them.
    #[pyo3(signature = (genomes, *, failed_legs = Vec::new(), duration = 5.0))]
    fn evaluate(
        &self,
        py: Python<'_>,
        genomes: Floats2<'_>,
        failed_legs: Vec<usize>,
        duration: f64,
    ) -> PyResult<Evaluations> {
        let genes: Vec<f64> = arrays::genomes(&genomes)?
            .iter()
            .flat_map(|g| g.0)
            .collect();
        checked_walk(&failed_legs, duration)?;
        let walk = pb::WalkSettings {
            failed_legs: failed_legs.iter().map(|&l| l as u32).collect(),
            duration_s: duration,
        };
        let per_call = MAX_GENOMES_PER_BATCH * GENOME_LEN;
        let mut calls: Vec<_> = genes
            .chunks(per_call)
            .map(|part| {
                let mut client = self.client.clone();
                let request = pb::EvaluateRequest {
                    genomes: part.to_vec(),
                    walk: Some(walk.clone()),
                };
                self.runtime
                    .spawn(async move { client.evaluate(request).await })
            })
            .collect();
        // Waited for a tenth of a second at a time, so Ctrl-C in Python stops the wait (the
        // master walks the batch to its end and drops the results).
        let mut replies = Vec::with_capacity(calls.len());
        for i in 0..calls.len() {
            loop {
                let call = &mut calls[i];
                let waited = py.detach(|| {
                    self.runtime
                        .block_on(async { tokio::time::timeout(POLL, call).await })
                });
                match waited {
                    Ok(Ok(reply)) => replies.push(reply.map(|r| r.into_inner())),
                    Ok(Err(e)) => replies.push(Err(tonic::Status::internal(e.to_string()))),
                    Err(_) => {
                        if let Err(interrupted) = py.check_signals() {
                            calls.iter().for_each(|c| c.abort());
                            return Err(interrupted);
                        }
                        continue;
                    }
                }
                break;
            }
        }
        let mut walks = Walks::default();
        for reply in replies {
            let reply = reply.map_err(|status| call_error(&self.url, status))?;
            if let Some(&bad) = reply
                .endings
                .iter()
                .find(|&&e| e < 0 || e as usize >= OUTCOMES.len())
            {
                return Err(PyRuntimeError::new_err(format!(
                    "the master at {} sent an unknown ending {bad}: is it a newer gaitmap?",
                    self.url
                )));
            }
            walks.performance.extend(reply.performance);
            walks.descriptors.extend(reply.descriptors);
            walks
                .endings
                .extend(reply.endings.iter().map(|&e| e as usize));
            walks.stop_steps.extend(reply.stop_steps);
        }
        if walks.performance.len() != genes.len() / GENOME_LEN {
            return Err(PyRuntimeError::new_err(format!(
                "the master at {} answered {} walks for {} genomes",
                self.url,
                walks.performance.len(),
                genes.len() / GENOME_LEN
            )));
        }
        evaluations(py, walks, duration)
    }

    /// The master's address.
    #[getter]
    fn url(&self) -> &str {
        &self.url
    }
}
