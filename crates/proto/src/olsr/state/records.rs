//! Per-originator records of one repository: a hashed index from node id
//! into a dense vector. A hash table of the records themselves would leave
//! up to half of its slots, each the size of a record, empty; here only
//! the index (8 bytes a slot) has slack.

use rustc_hash::FxHashMap;

use crate::NodeId;

/// Records by node id, in no particular order.
#[derive(Debug, Clone)]
pub struct Records<V> {
    index: FxHashMap<NodeId, u32>,
    slots: Vec<(NodeId, V)>,
}

impl<V> Default for Records<V> {
    fn default() -> Self {
        Records { index: FxHashMap::default(), slots: Vec::new() }
    }
}

impl<V: Default> Records<V> {
    /// The record of `id`, if any.
    pub fn get(&self, id: NodeId) -> Option<&V> {
        self.index.get(&id).map(|&k| &self.slots[k as usize].1)
    }

    /// The record of `id`, made empty if there was none.
    pub fn get_or_default(&mut self, id: NodeId) -> &mut V {
        let slots = &mut self.slots;
        let k = *self.index.entry(id).or_insert_with(|| {
            slots.push((id, V::default()));
            (slots.len() - 1) as u32
        });
        &mut self.slots[k as usize].1
    }

    /// Removes the record of `id`.
    pub fn remove(&mut self, id: NodeId) {
        let Some(k) = self.index.remove(&id) else { return };
        self.slots.swap_remove(k as usize);
        if let Some(&(moved, _)) = self.slots.get(k as usize) {
            self.index.insert(moved, k);
        }
    }

    /// Every record with its id, in no particular order.
    pub fn iter(&self) -> impl Iterator<Item = (NodeId, &V)> + '_ {
        self.slots.iter().map(|(id, v)| (*id, v))
    }

    /// Keeps the records `keep` accepts (it may change them).
    pub fn retain(&mut self, mut keep: impl FnMut(NodeId, &mut V) -> bool) {
        let before = self.slots.len();
        self.slots.retain_mut(|(id, v)| keep(*id, v));
        if self.slots.len() != before {
            self.index.clear();
            self.index.extend(self.slots.iter().enumerate().map(|(k, (id, _))| (*id, k as u32)));
        }
        // Bound the slack a shrinking set leaves behind.
        if self.slots.capacity() > 2 * self.slots.len() + 16 {
            self.slots.shrink_to_fit();
            self.index.shrink_to_fit();
        }
    }

    /// Number of records.
    #[cfg(test)]
    pub fn len(&self) -> usize {
        self.slots.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn records_survive_removals_and_retains_around_them() {
        let mut r: Records<u32> = Records::default();
        for id in [7, 3, 9, 1, 5] {
            *r.get_or_default(id) = id * 10;
        }
        r.remove(3);
        r.remove(4);
        assert_eq!(r.get(3), None);
        assert_eq!(r.len(), 4);
        for id in [7, 9, 1, 5] {
            assert_eq!(r.get(id), Some(&(id * 10)), "record {id} after a removal");
        }
        r.retain(|id, v| {
            *v += 1;
            id != 9
        });
        let mut all: Vec<(NodeId, u32)> = r.iter().map(|(id, v)| (id, *v)).collect();
        all.sort();
        assert_eq!(all, vec![(1, 11), (5, 51), (7, 71)]);
        assert_eq!(r.get(5), Some(&51));
        assert_eq!(*r.get_or_default(2), 0);
    }
}
