//! Per-edge estimator data (e.g. Belief Roadmap transfer matrices), prepared lazily and at
//! most once per edge, and the collision-risk model the searches price edges with.

use std::sync::OnceLock;

use tmpnav_ekf::Estimator;

use crate::{
    EdgeId, PrmError, parallel::default_threads, parallel::parallel_map, roadmap::Roadmap,
};

/// The collision risk of one edge from one belief ([`Prepared::risk_bounded`]): an upper
/// bound now, the value on demand.
#[derive(Debug, Clone, Copy)]
pub struct EdgeRisk<'a> {
    /// At least [`Self::exact`].
    pub bound: f64,
    /// What the value is computed from, when it was not computed yet.
    lazy: Option<(
        &'a crate::risk::RiskModel,
        &'a Roadmap,
        nalgebra::Matrix3<f64>,
        EdgeId,
    )>,
}

impl EdgeRisk<'_> {
    fn known(value: f64) -> Self {
        Self {
            bound: value,
            lazy: None,
        }
    }

    /// The risk: [`Prepared::risk`] of the same belief and edge, bit for bit.
    pub fn exact(&self) -> f64 {
        match &self.lazy {
            Some((model, roadmap, turned, id)) => model.edge_risk_turned(roadmap, turned, *id),
            None => self.bound,
        }
    }
}

/// One edge's prepared data, or why the estimator refused the edge.
type Slot<E> = Result<<E as Estimator>::Edge, tmpnav_ekf::EkfError>;

/// A roadmap's per-edge estimator data (e.g. transfer matrices), prepared on first use:
/// most searches propagate along a small share of the edges. Each edge is prepared at most
/// once, whichever threads ask for it.
#[derive(Debug, Clone)]
pub struct Prepared<E: Estimator> {
    /// The estimator.
    pub estimator: E,
    /// `edges[id]`: what `estimator.prepare` computed (or refused) for edge `id`, once asked;
    /// boxed so that the slots of edges never asked for cost a pointer, not a transfer
    /// (a few MB a roadmap to allocate and touch at every `create`).
    // Spelt out, not `Slot<E>`: derive only bounds `E::Edge` when it sees the projection.
    #[allow(clippy::type_complexity)]
    pub(crate) edges: Vec<OnceLock<Box<Result<E::Edge, tmpnav_ekf::EkfError>>>>,
    /// The collision-risk model the searches price edges with (none: every edge has
    /// risk 0 and a search's collision budget is never reached).
    pub risk: Option<std::sync::Arc<crate::risk::RiskModel>>,
}

impl<E: Estimator> Prepared<E> {
    /// Estimator data for the edges of `roadmap`, each prepared when first needed
    /// ([`Prepared::prepare_all`] does them all at once, in parallel).
    pub fn new(estimator: E, roadmap: &Roadmap) -> Result<Self, PrmError> {
        Ok(Self {
            estimator,
            edges: (0..roadmap.edges.len()).map(|_| OnceLock::new()).collect(),
            risk: None,
        })
    }

    /// This data with a collision-risk model for the searches to use.
    pub fn with_risk(mut self, risk: std::sync::Arc<crate::risk::RiskModel>) -> Self {
        self.risk = Some(risk);
        self
    }

    /// The collision-risk bound of driving edge `id` from `belief` ([`crate::risk`]); 0
    /// without a risk model.
    pub fn risk(&self, roadmap: &Roadmap, belief: &tmpnav_ekf::Belief, id: EdgeId) -> f64 {
        self.risk
            .as_ref()
            .map_or(0.0, |r| r.edge_risk(roadmap, belief, id))
    }

    /// [`Self::risk`] with every position covariance the bound reads scaled by `factor`
    /// ([`crate::risk::RiskModel::edge_risk_scaled`]); 0 without a risk model.
    pub fn risk_scaled(
        &self,
        roadmap: &Roadmap,
        belief: &tmpnav_ekf::Belief,
        id: EdgeId,
        factor: f64,
    ) -> f64 {
        self.risk
            .as_ref()
            .map_or(0.0, |r| r.edge_risk_scaled(roadmap, belief, id, factor))
    }

    /// [`Self::risk`] in two parts: an upper bound, from a table for most beliefs
    /// ([`crate::risk::RiskModel::edge_risk_bound`], which tries a tighter one when
    /// `fits` refuses the first), and the value itself when asked ([`EdgeRisk::exact`],
    /// the same bits as [`Self::risk`]), for a search that needs the value only for some
    /// of the edges it prices.
    pub fn risk_bounded<'a>(
        &'a self,
        roadmap: &'a Roadmap,
        belief: &tmpnav_ekf::Belief,
        id: EdgeId,
        fits: impl Fn(f64) -> bool,
    ) -> EdgeRisk<'a> {
        let Some(model) = self.risk.as_deref() else {
            return EdgeRisk::known(0.0);
        };
        let Some(turned) = model.turned(roadmap, belief, id) else {
            return EdgeRisk::known(model.edge_risk(roadmap, belief, id));
        };
        match model.edge_risk_bound(roadmap, &turned, id, fits) {
            Some(bound) => EdgeRisk {
                bound,
                lazy: Some((model, roadmap, turned, id)),
            },
            None => EdgeRisk::known(model.edge_risk_turned(roadmap, &turned, id)),
        }
    }

    /// Number of edges (prepared or not).
    pub fn len(&self) -> usize {
        self.edges.len()
    }

    /// Whether there are no edges.
    pub fn is_empty(&self) -> bool {
        self.edges.is_empty()
    }

    /// Number of edges prepared so far.
    pub fn prepared_count(&self) -> usize {
        self.edges.iter().filter(|e| e.get().is_some()).count()
    }

    fn slot(&self, roadmap: &Roadmap, id: EdgeId) -> &Slot<E> {
        self.edges[id].get_or_init(|| Box::new(self.estimator.prepare(&roadmap.edges[id].drive)))
    }

    /// The data of edge `id`, prepared now if it was not yet; the estimator's refusal if it
    /// refused the edge.
    pub fn edge(&self, roadmap: &Roadmap, id: EdgeId) -> Result<&E::Edge, PrmError> {
        self.slot(roadmap, id)
            .as_ref()
            .map_err(|e| e.clone().into())
    }

    /// Prepares every edge not prepared yet, over [`default_threads`] threads; the first
    /// refusal (by edge id), if any. For searches that will touch every edge anyway.
    pub fn prepare_all(&self, roadmap: &Roadmap) -> Result<(), PrmError>
    where
        E: Sync,
    {
        self.prepare_all_with_threads(roadmap, default_threads())
    }

    /// [`Prepared::prepare_all`] over `threads` threads (the data do not depend on it).
    pub fn prepare_all_with_threads(
        &self,
        roadmap: &Roadmap,
        threads: usize,
    ) -> Result<(), PrmError>
    where
        E: Sync,
    {
        let ids: Vec<EdgeId> = (0..self.edges.len()).collect();
        parallel_map(&ids, threads, |&id| self.slot(roadmap, id).is_ok())
            .iter()
            .position(|ok| !ok)
            .map_or(Ok(()), |id| self.edge(roadmap, id).map(|_| ()))
    }

    /// Propagates `belief` along edge `id` (an edge the estimator refused to prepare is
    /// propagated without its data: the same belief, the slow way).
    pub fn propagate(
        &self,
        roadmap: &Roadmap,
        belief: &tmpnav_ekf::Belief,
        id: EdgeId,
    ) -> tmpnav_ekf::Belief {
        let drive = &roadmap.edges[id].drive;
        match self.slot(roadmap, id) {
            Ok(edge) => self.estimator.propagate(belief, drive, edge),
            Err(_) => self.estimator.propagate_unprepared(belief, drive),
        }
    }
}
