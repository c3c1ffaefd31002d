//! Clearances kept for states that the certified check has proven free, so that an edge
//! starting at such a state does not compute them again.
//!
//! Why: a tree planner's edges start at tree nodes, and every node but the roots was the
//! end of an edge the certified check proved, whose clearances it computed then. On the
//! Jaco's RRT-Connect run a proven edge evaluates about 3.4 states, one of them its start;
//! that start's clearances are a property of the state alone (lower bounds of its distances,
//! capped for the edge they were computed for, which only makes them smaller), so they are
//! as good for the next edge from it.
//!
//! The store is direct-mapped by a hash of the state's bits, a few MiB per thread and
//! model: a collision replaces the older entry, and a lookup matches only on the exact
//! state, so what is read is always what was written for that state.
//!
//! What a sweep reads here changes how many states it evaluates (a kept value capped for
//! another edge may cost a split), not whether it is proven: so that a run's counts depend
//! on its seed alone and not on what the thread checked before, `planning::plan` and the
//! trajectory checks start by forgetting (`forget`, O(1)).

/// Bytes of kept entries per thread and model, at most.
const BUDGET: usize = 4 << 20;
/// Most entries (a power of two).
const MAX_SLOTS: usize = 1 << 14;
/// Entries of a new store: it doubles as it fills, so that a short run touches (and
/// page-faults in) only the memory it uses. A 4 MiB store made at once cost a 3 ms plan
/// 6-10 % in page faults.
const FIRST_SLOTS: usize = 64;
/// Models kept per thread (most recently used first); a thread rarely checks more.
const MODELS: usize = 4;

/// The entries of one model.
struct Store {
    model: u64,
    dof: usize,
    block: usize,
    /// The most slots this model's entries may take (a power of two).
    max_slots: usize,
    /// Entries written since the store last grew (or forgot): it doubles when they reach
    /// its size.
    writes: usize,
    /// The current generation: entries of older ones are forgotten.
    generation: u32,
    /// Per slot: the generation it was written in (0: never), its state (`dof` values)
    /// and clearance block.
    written: Vec<u32>,
    states: Vec<f64>,
    blocks: Vec<f32>,
}

impl Store {
    fn new(model: u64, dof: usize, block: usize) -> Store {
        let entry = dof * 8 + block * 4 + 4;
        let fit = (BUDGET / entry.max(1)).max(1);
        // the largest power of two that fits, at most MAX_SLOTS
        let max_slots = (1usize << (usize::BITS - 1 - fit.leading_zeros())).min(MAX_SLOTS);
        Store::with_slots(model, dof, block, max_slots, FIRST_SLOTS.min(max_slots))
    }

    fn with_slots(model: u64, dof: usize, block: usize, max_slots: usize, slots: usize) -> Store {
        Store {
            model,
            dof,
            block,
            max_slots,
            writes: 0,
            generation: 1,
            written: vec![0; slots],
            states: vec![0.0; slots * dof],
            blocks: vec![0.0; slots * block],
        }
    }

    fn slot(&self, q: &[f64]) -> usize {
        // a multiplicative mix of the values' bits, folded: states that differ anywhere
        // spread out
        let mut h: u64 = 0;
        for v in q {
            h = (h ^ v.to_bits())
                .wrapping_mul(0x9e37_79b9_7f4a_7c15)
                .rotate_left(27);
        }
        ((h ^ (h >> 32)) as usize) & (self.written.len() - 1)
    }

    fn put(&mut self, q: &[f64], block: &[f32]) {
        let i = self.slot(q);
        self.written[i] = self.generation;
        self.states[i * self.dof..(i + 1) * self.dof].copy_from_slice(q);
        self.blocks[i * self.block..(i + 1) * self.block].copy_from_slice(block);
        self.writes += 1;
    }

    /// Twice the slots, with the current entries moved over.
    fn grow(&mut self) {
        let slots = 2 * self.written.len();
        let mut bigger = Store::with_slots(self.model, self.dof, self.block, self.max_slots, slots);
        for i in 0..self.written.len() {
            if self.written[i] == self.generation {
                bigger.put(
                    &self.states[i * self.dof..(i + 1) * self.dof],
                    &self.blocks[i * self.block..(i + 1) * self.block],
                );
            }
        }
        bigger.writes = 0;
        *self = bigger;
    }
}

/// The kept clearances of a thread, for the few models it checks.
#[derive(Default)]
pub struct Kept {
    stores: Vec<Store>,
}

impl Kept {
    /// Forgets every entry (a new generation).
    pub fn forget(&mut self) {
        for s in &mut self.stores {
            if s.generation == u32::MAX {
                s.written.fill(0);
                s.generation = 0;
            }
            s.generation += 1;
            s.writes = 0;
        }
    }

    /// The store of `model` (made on first use), moved to the front.
    fn store(&mut self, model: u64, dof: usize, block: usize) -> &mut Store {
        match self.stores.iter().position(|s| s.model == model) {
            // already in front, as on every call but the first after a switch of model
            Some(0) => {}
            Some(i) => {
                let s = self.stores.remove(i);
                self.stores.insert(0, s);
            }
            None => {
                self.stores.truncate(MODELS - 1);
                self.stores.insert(0, Store::new(model, dof, block));
            }
        }
        let s = &mut self.stores[0];
        if s.dof != dof || s.block != block {
            *s = Store::new(model, dof, block);
        }
        s
    }

    /// Keeps `block`, the clearances of state `q` of `model`.
    pub fn keep(&mut self, model: u64, q: &[f64], block: &[f32]) {
        let s = self.store(model, q.len(), block.len());
        if s.writes >= s.written.len() && s.written.len() < s.max_slots {
            s.grow();
        }
        s.put(q, block);
    }

    /// The block kept for state `q` of `model` (with `block` values), if any.
    pub fn get(&mut self, model: u64, q: &[f64], block: usize) -> Option<&[f32]> {
        let s = self.store(model, q.len(), block);
        let i = s.slot(q);
        if s.written[i] != s.generation || s.states[i * s.dof..(i + 1) * s.dof] != *q {
            return None;
        }
        Some(&s.blocks[i * s.block..(i + 1) * s.block])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// What is read back is what was kept for that exact state and model; another state,
    /// even one bit away, or another model reads nothing, and a colliding slot holds the
    /// newer entry.
    #[test]
    fn reads_back_only_the_exact_state() {
        let mut k = Kept::default();
        let a = [0.1, -0.2, 0.3];
        k.keep(7, &a, &[1.0, 2.0]);
        assert_eq!(k.get(7, &a, 2), Some(&[1.0f32, 2.0][..]));
        let near = [0.1, -0.2, f64::from_bits(0.3f64.to_bits() + 1)];
        assert_eq!(k.get(7, &near, 2), None);
        assert_eq!(k.get(8, &a, 2), None);
        // another model in between keeps model 7's entries
        k.keep(8, &a, &[5.0, 6.0]);
        assert_eq!(k.get(7, &a, 2), Some(&[1.0f32, 2.0][..]));
        assert_eq!(k.get(8, &a, 2), Some(&[5.0f32, 6.0][..]));
        // a state in the same slot replaces the older one
        let s = k.store(7, 3, 2);
        let slot = s.slot(&a);
        let mut other = None;
        for i in 0..1_000_000u64 {
            let q = [i as f64, 1.0, 2.0];
            if s.slot(&q) == slot {
                other = Some(q);
                break;
            }
        }
        let other = other.expect("a state in the same slot");
        k.keep(7, &other, &[3.0, 4.0]);
        assert_eq!(k.get(7, &a, 2), None);
        assert_eq!(k.get(7, &other, 2), Some(&[3.0f32, 4.0][..]));
        // forgotten: nothing is read until kept again
        k.forget();
        assert_eq!(k.get(7, &other, 2), None);
        assert_eq!(k.get(8, &a, 2), None);
        k.keep(8, &a, &[5.0, 6.0]);
        assert_eq!(k.get(8, &a, 2), Some(&[5.0f32, 6.0][..]));
    }

    /// The store fits its budget, with a power of two of slots, for small and large
    /// models; it grows as entries come, and keeps them when it does.
    #[test]
    fn stores_fit_the_budget_and_grow_keeping_their_entries() {
        for (dof, block) in [(2, 3), (6, 83), (7, 400), (7, 100_000)] {
            let s = Store::new(1, dof, block);
            assert!(s.max_slots.is_power_of_two() && s.max_slots <= MAX_SLOTS);
            assert!(s.max_slots == 1 || s.max_slots * (dof * 8 + block * 4 + 4) <= BUDGET);
            assert!(s.written.len() <= s.max_slots);
        }
        let mut k = Kept::default();
        let states: Vec<[f64; 6]> = (0..20_000)
            .map(|i| [i as f64 * 0.001, 0.5, -0.25, 1.0, 2.0, (i % 7) as f64])
            .collect();
        for (i, q) in states.iter().enumerate() {
            k.keep(3, q, &[i as f32; 83]);
        }
        let s = &k.stores[0];
        assert_eq!(s.written.len(), s.max_slots, "grown to its budget");
        // the newest entries are all still there (the store is as full as a direct map
        // can be, and the last few hundred written rarely share a slot)
        let found = states[19_900..]
            .iter()
            .enumerate()
            .filter(|(i, q)| k.get(3, &q[..], 83) == Some(&[(19_900 + i) as f32; 83][..]))
            .count();
        assert!(found >= 95, "{found} of the last 100 kept");
        // what is read is always what was kept for that state
        for (i, q) in states.iter().enumerate() {
            if let Some(b) = k.get(3, q, 83) {
                assert_eq!(b, &[i as f32; 83][..]);
            }
        }
    }
}
