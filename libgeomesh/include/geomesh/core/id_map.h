#pragma once
/// \file id_map.h
/// A hash map from 64-bit keys (grid cells, face ids) to values, for the spatial searches that
/// look keys up millions of times: open addressing with linear probing in one array of a power
/// of two slots, a mixing hash (no division) and deletion by backward shift (no tombstones, so
/// a map that keeps changing, as a dynamic index does, stays as fast as a fresh one). It is not
/// iterable: the searches never need an order, so nothing can come to depend on one.

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

namespace geomesh {

template <class V>
class IdMap {
public:
    IdMap() = default;
    IdMap(const IdMap&) = default;
    IdMap& operator=(const IdMap&) = default;
    // A moved-from map is empty (and safe to use), as a std::unordered_map is.
    IdMap(IdMap&& o) noexcept
        : slots_(std::move(o.slots_)),
          mask_(std::exchange(o.mask_, 0)),
          size_(std::exchange(o.size_, 0)) {
        o.slots_.clear();
    }
    IdMap& operator=(IdMap&& o) noexcept {
        slots_ = std::move(o.slots_);
        o.slots_.clear();
        mask_ = std::exchange(o.mask_, 0);
        size_ = std::exchange(o.size_, 0);
        return *this;
    }

    /// The value of `key`, or nullptr.
    V* find(std::uint64_t key) {
        if (size_ == 0) return nullptr;
        for (std::size_t i = home(key);; i = (i + 1) & mask_) {
            if (!slots_[i].used) return nullptr;
            if (slots_[i].key == key) return &slots_[i].value;
        }
    }
    const V* find(std::uint64_t key) const { return const_cast<IdMap*>(this)->find(key); }
    bool contains(std::uint64_t key) const { return find(key) != nullptr; }

    /// The value of `key`, value-initialised first when absent.
    V& operator[](std::uint64_t key) {
        if (V* v = find(key)) return *v;
        if (4 * (size_ + 1) > 3 * slots_.size()) grow();  // at most 3/4 full
        std::size_t i = home(key);
        while (slots_[i].used) i = (i + 1) & mask_;
        slots_[i].used = true;
        slots_[i].key = key;
        slots_[i].value = V();
        ++size_;
        return slots_[i].value;
    }

    /// Removes `key`; false when it was absent.
    bool erase(std::uint64_t key) {
        if (size_ == 0) return false;
        std::size_t i = home(key);
        for (;; i = (i + 1) & mask_) {
            if (!slots_[i].used) return false;
            if (slots_[i].key == key) break;
        }
        // Backward shift: move each later entry of the run whose home does not lie after the
        // hole into the hole, so every key stays reachable from its home without a gap.
        for (std::size_t j = (i + 1) & mask_; slots_[j].used; j = (j + 1) & mask_) {
            const std::size_t h = home(slots_[j].key);
            if (((j - h) & mask_) >= ((j - i) & mask_)) {
                slots_[i].key = slots_[j].key;
                slots_[i].value = std::move(slots_[j].value);
                i = j;
            }
        }
        slots_[i].used = false;
        slots_[i].value = V();
        --size_;
        return true;
    }

    std::size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }

private:
    struct Slot {
        std::uint64_t key = 0;
        bool used = false;
        V value{};
    };
    std::size_t home(std::uint64_t key) const {
        // splitmix64's finaliser: grid keys differ in a few bits of each coordinate field.
        key ^= key >> 30;
        key *= 0xbf58476d1ce4e5b9ULL;
        key ^= key >> 27;
        key *= 0x94d049bb133111ebULL;
        key ^= key >> 31;
        return static_cast<std::size_t>(key) & mask_;
    }
    void grow() {
        std::vector<Slot> old = std::move(slots_);
        slots_.assign(old.empty() ? 16 : 2 * old.size(), Slot());
        mask_ = slots_.size() - 1;
        size_ = 0;
        for (Slot& s : old) {
            if (!s.used) continue;
            std::size_t i = home(s.key);
            while (slots_[i].used) i = (i + 1) & mask_;
            slots_[i].used = true;
            slots_[i].key = s.key;
            slots_[i].value = std::move(s.value);
            ++size_;
        }
    }

    std::vector<Slot> slots_;
    std::size_t mask_ = 0;
    std::size_t size_ = 0;
};

}  // namespace geomesh
