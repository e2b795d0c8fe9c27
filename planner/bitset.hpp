#pragma once
/// \file A dynamic bitset on 64-bit machine words: the domain and row type of
/// the planner's CSP (forward checking is `domain &= row`, an empty domain is
/// a word scan). A value type; not thread-safe for concurrent mutation.
#include <bit>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace teamgrasp::planner {

class Bitset {
 public:
  using Word = std::uint64_t;
  static constexpr std::size_t kWordBits = 64;

  Bitset() = default;
  /// n bits, all clear (or all set when `value`).
  explicit Bitset(std::size_t n, bool value = false);

  std::size_t size() const { return size_; }
  std::size_t word_count() const { return words_.size(); }
  const Word* words() const { return words_.data(); }
  Word* words() { return words_.data(); }

  bool test(std::size_t i) const { return (words_[i / kWordBits] >> (i % kWordBits)) & 1u; }
  void set(std::size_t i) { words_[i / kWordBits] |= Word{1} << (i % kWordBits); }
  void reset(std::size_t i) { words_[i / kWordBits] &= ~(Word{1} << (i % kWordBits)); }
  void set_all();
  void reset_all();

  /// Number of set bits.
  std::size_t count() const;
  /// count() when it is below `limit`, else some number >= limit (the
  /// count stops there: MRV only needs to know a domain is no smaller).
  std::size_t count_below(std::size_t limit) const;
  bool any() const;
  bool none() const { return !any(); }
  /// Index of the first set bit at or after `from`, or size() when none.
  std::size_t find_next(std::size_t from) const;
  std::size_t find_first() const { return find_next(0); }

  /// this &= other (same size). Returns whether any bit remains set.
  bool and_with(const Word* other);
  bool and_with(const Bitset& other) { return and_with(other.words()); }
  /// this &= ~other (same size). Returns whether any bit remains set.
  bool and_not_with(const Bitset& other);
  /// Whether this and other (same size) share a set bit.
  bool intersects(const Bitset& other) const {
    for (std::size_t w = 0; w < words_.size(); ++w)
      if (words_[w] & other.words_[w]) return true;
    return false;
  }
  /// this |= other (same size).
  void or_with(const Bitset& other);
  /// Clears every bit outside [first, last). Returns whether any bit remains set.
  bool keep_range(std::size_t first, std::size_t last);
  /// Index of the k-th set bit (k from 0), or size() when there are fewer.
  std::size_t nth_set(std::size_t k) const;

  bool operator==(const Bitset& o) const { return size_ == o.size_ && words_ == o.words_; }
  /// "0110..." with bit 0 first, for tests and messages.
  std::string to_string() const;

 private:
  void clear_padding();
  std::vector<Word> words_;
  std::size_t size_ = 0;
};

}  // namespace teamgrasp::planner
