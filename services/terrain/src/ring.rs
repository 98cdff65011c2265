//! Fixed-capacity ring buffer: storage is allocated once at construction, never per step.

#[derive(Debug, Clone)]
pub(crate) struct Ring<T: Copy> {
    data: Vec<T>,
    capacity: usize,
    /// Index the next push writes to once the ring is full.
    next: usize,
}

impl<T: Copy> Ring<T> {
    /// `capacity` must be >= 1 (checked by the config validation).
    pub(crate) fn new(capacity: usize) -> Self {
        Self {
            data: Vec::with_capacity(capacity),
            capacity,
            next: 0,
        }
    }

    pub(crate) fn push(&mut self, value: T) {
        if self.data.len() < self.capacity {
            // Within the preallocated capacity: no reallocation.
            self.data.push(value);
        } else {
            self.data[self.next] = value;
        }
        self.next = (self.next + 1) % self.capacity;
    }

    /// Empties the ring; its storage stays allocated.
    pub(crate) fn clear(&mut self) {
        self.data.clear();
        self.next = 0;
    }

    pub(crate) fn len(&self) -> usize {
        self.data.len()
    }

    pub(crate) fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    pub(crate) fn iter(&self) -> impl Iterator<Item = &T> {
        self.data.iter()
    }
}

#[cfg(test)]
mod tests {
    use super::Ring;

    #[test]
    fn keeps_the_last_capacity_values() {
        let mut r = Ring::new(3);
        assert!(r.is_empty());
        for v in 0..5 {
            r.push(v);
        }
        let mut got: Vec<i32> = r.iter().copied().collect();
        got.sort();
        assert_eq!(got, vec![2, 3, 4]);
        assert_eq!(r.len(), 3);
        r.clear();
        assert!(r.is_empty());
        r.push(7);
        assert_eq!(r.iter().copied().collect::<Vec<_>>(), vec![7]);
    }
}
