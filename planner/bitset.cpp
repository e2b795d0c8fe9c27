#include "planner/bitset.hpp"

#include <algorithm>

namespace teamgrasp::planner {

Bitset::Bitset(std::size_t n, bool value)
    : words_((n + kWordBits - 1) / kWordBits, value ? ~Word{0} : Word{0}), size_(n) {
  clear_padding();
}

void Bitset::clear_padding() {
  const std::size_t tail = size_ % kWordBits;
  if (tail && !words_.empty()) words_.back() &= (Word{1} << tail) - 1;
}

void Bitset::set_all() {
  for (auto& w : words_) w = ~Word{0};
  clear_padding();
}

void Bitset::reset_all() {
  for (auto& w : words_) w = 0;
}

// The MRV choice counts every open domain at every node. Without -mpopcnt
// (the default x86-64 target) std::popcount is a call into libgcc's table
// loop; a second clone with the POPCNT instruction is picked at load time
// on the processors that have it (every x86-64 since about 2008).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("popcnt", "default")))
#endif
std::size_t Bitset::count() const {
  std::size_t c = 0;
  for (Word w : words_) c += static_cast<std::size_t>(std::popcount(w));
  return c;
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
__attribute__((target_clones("popcnt", "default")))
#endif
std::size_t Bitset::count_below(std::size_t limit) const {
  std::size_t c = 0;
  for (Word w : words_) {
    c += static_cast<std::size_t>(std::popcount(w));
    if (c >= limit) return c;
  }
  return c;
}

bool Bitset::any() const {
  for (Word w : words_)
    if (w) return true;
  return false;
}

std::size_t Bitset::find_next(std::size_t from) const {
  if (from >= size_) return size_;
  std::size_t wi = from / kWordBits;
  Word w = words_[wi] & (~Word{0} << (from % kWordBits));
  while (true) {
    if (w) {
      const std::size_t i = wi * kWordBits + static_cast<std::size_t>(std::countr_zero(w));
      return i < size_ ? i : size_;
    }
    if (++wi >= words_.size()) return size_;
    w = words_[wi];
  }
}

bool Bitset::and_with(const Word* other) {
  Word acc = 0;
  for (std::size_t i = 0; i < words_.size(); ++i) {
    words_[i] &= other[i];
    acc |= words_[i];
  }
  return acc != 0;
}

bool Bitset::and_not_with(const Bitset& other) {
  Word any = 0;
  for (std::size_t w = 0; w < words_.size(); ++w) any |= (words_[w] &= ~other.words_[w]);
  return any != 0;
}

void Bitset::or_with(const Bitset& other) {
  for (std::size_t i = 0; i < words_.size(); ++i) words_[i] |= other.words_[i];
}

bool Bitset::keep_range(std::size_t first, std::size_t last) {
  last = std::min(last, size_);
  if (first >= last) {
    reset_all();
    return false;
  }
  const std::size_t fw = first / kWordBits, lw = (last - 1) / kWordBits;
  Word acc = 0;
  for (std::size_t w = 0; w < words_.size(); ++w) {
    if (w < fw || w > lw) {
      words_[w] = 0;
      continue;
    }
    Word m = ~Word{0};
    if (w == fw) m &= ~Word{0} << (first % kWordBits);
    if (w == lw && last % kWordBits) m &= (Word{1} << (last % kWordBits)) - 1;
    words_[w] &= m;
    acc |= words_[w];
  }
  return acc != 0;
}

std::size_t Bitset::nth_set(std::size_t k) const {
  for (std::size_t w = 0; w < words_.size(); ++w) {
    const auto c = static_cast<std::size_t>(std::popcount(words_[w]));
    if (k < c) {
      Word x = words_[w];
      for (std::size_t i = 0; i < k; ++i) x &= x - 1;
      return w * kWordBits + static_cast<std::size_t>(std::countr_zero(x));
    }
    k -= c;
  }
  return size_;
}

std::string Bitset::to_string() const {
  std::string s(size_, '0');
  for (std::size_t i = 0; i < size_; ++i)
    if (test(i)) s[i] = '1';
  return s;
}

}  // namespace teamgrasp::planner
