#!/usr/bin/env bash
# Post-link check of a bare-metal ELF: fails if the image can reach a real heap allocator or
# the C++ exception machinery. Run POST_BUILD on every bare-metal image (tests/baremetal).
#
#   check-baremetal-symbols.sh [--nm NM] [--size SIZE] [--objdump OBJDUMP]
#                              [--delete-on-failure] IMAGE.elf
#
# What is forbidden, and why these names:
#   * newlib's allocator (malloc, free, calloc, realloc, memalign, their _r variants, ...)
#     and _sbrk/_sbrk_r. The images link with -Wl,--wrap=<each of them>, which rewrites every
#     *reference* to SYMBOL into __wrap_SYMBOL (a trap). So the real SYMBOL can only be in the
#     ELF if something asked for __real_SYMBOL or an allocator object was pulled some other
#     way. The __wrap_* traps are allowed and expected.
#   * C++ exceptions: __cxa_allocate_exception / __cxa_throw / __cxa_rethrow / catch support,
#     the personality routine (__gxx_personality_v0), the unwinder (_Unwind_*,
#     __gnu_Unwind_*, __aeabi_unwind_cpp_pr*), std::terminate and the std::__throw_* helpers
#     (each of which is a throw), the exception-safe guard helpers' throw path. Each of them
#     drags in the unwinder and, through __cxa_allocate_exception, malloc.
# Replacement operator new/delete (they trap) and __cxa_pure_virtual are ours and allowed.
#
# Also prints arm-none-eabi-size figures, the allocation traps present and which functions
# reference them (references only: whether one is ever executed is what the qemu runs with the
# traps armed prove).
set -u
NM=arm-none-eabi-nm
SIZE=arm-none-eabi-size
OBJDUMP=""
delete_on_failure=0
elf=""
while [ $# -gt 0 ]; do
  case "$1" in
    --nm) NM=$2; shift 2 ;;
    --size) SIZE=$2; shift 2 ;;
    --objdump) OBJDUMP=$2; shift 2 ;;
    --delete-on-failure) delete_on_failure=1; shift ;;
    -h | --help) sed -n '2,30p' "$0"; exit 0 ;;
    -*) echo "check-baremetal-symbols: unknown option $1" >&2; exit 2 ;;
    *) elf=$1; shift ;;
  esac
done
if [ -z "$elf" ] || [ ! -f "$elf" ]; then
  echo "usage: $0 [--nm NM] [--size SIZE] [--objdump OBJDUMP] [--delete-on-failure] IMAGE.elf" >&2
  exit 2
fi
name=$(basename "$elf")

# Exact (mangled) names.
FORBIDDEN_EXACT=(
  # heap
  malloc free calloc realloc memalign aligned_alloc posix_memalign valloc pvalloc
  _malloc_r _free_r _calloc_r _realloc_r _memalign_r _malloc_usable_size_r _mallinfo_r
  __malloc_lock __malloc_unlock
  _sbrk _sbrk_r sbrk
  # C++ exceptions
  __cxa_allocate_exception __cxa_free_exception __cxa_allocate_dependent_exception
  __cxa_throw __cxa_rethrow __cxa_begin_catch __cxa_end_catch __cxa_current_exception_type
  __cxa_get_exception_ptr __cxa_call_unexpected __cxa_call_terminate __cxa_end_cleanup
  __cxa_get_globals __cxa_get_globals_fast __cxa_init_primary_exception
  __cxa_throw_bad_array_new_length __cxa_bad_cast __cxa_bad_typeid
  __gxx_personality_v0 __gcc_personality_v0
  __aeabi_unwind_cpp_pr0 __aeabi_unwind_cpp_pr1 __aeabi_unwind_cpp_pr2
  _ZSt9terminatev                      # std::terminate()
  _ZSt10unexpectedv                    # std::unexpected()
  _ZN10__cxxabiv111__terminateEPFvvE   # __cxxabiv1::__terminate(void (*)())
  _ZSt13set_terminatePFvvE             # std::set_terminate
)
# Patterns (extended regular expressions, matched by awk against the mangled name).
FORBIDDEN_PATTERNS=(
  '^_Unwind_'            # _Unwind_RaiseException, _Unwind_Resume, ...
  '^__gnu_Unwind_'       # ARM EHABI unwinder internals
  '^___Unwind_'
  '^_ZSt[0-9]+__throw_'  # std::__throw_bad_alloc(), std::__throw_length_error(char const*), ...
  '^_ZTISt9bad_alloc$'   # typeinfo of std::bad_alloc: something throws or catches it
  '^_ZTISt9exception$'
)

syms=$("$NM" "$elf") || { echo "check-baremetal-symbols: $NM failed on $elf" >&2; exit 2; }

# nm lines are "ADDR TYPE NAME" or "TYPE NAME" (undefined / weak undefined): the name is the
# last field, the type the one before it. Any appearance counts, weak undefined included.
mapfile -t bad < <(awk -v exact="${FORBIDDEN_EXACT[*]}" -v pats="${FORBIDDEN_PATTERNS[*]}" '
  BEGIN { n = split(exact, e, " "); for (i = 1; i <= n; i++) ex[e[i]] = 1; np = split(pats, pt, " ") }
  NF >= 2 {
    sym = $NF; type = $(NF - 1); hit = (sym in ex)
    for (i = 1; !hit && i <= np; i++) if (sym ~ pt[i]) hit = 1
    if (hit) print sym " (" type ")"
  }' <<<"$syms")

echo "== $name: size"
"$SIZE" "$elf"
"$SIZE" -A "$elf" | awk 'NR<=2 || ($2+0 > 0 && $1 !~ /^\.(debug|comment|ARM\.attributes)/)'
sec() { "$SIZE" -A "$elf" | awk -v s="$1" '$1==s {print $2+0; f=1} END {if(!f) print 0}'; }
text=$("$SIZE" "$elf" | awk 'NR==2 {print $1}')
data=$("$SIZE" "$elf" | awk 'NR==2 {print $2}')
bss=$("$SIZE" "$elf" | awk 'NR==2 {print $3}')
stack=$(sec .stack)
ram_static=$(($(sec .data) + $(sec .bss)))
# Berkeley "data" also counts .init_array (writable, but kept in flash), so RAM is taken from the
# .data and .bss sections themselves; flash is text + data (the .data load image included).
echo "   flash (text+data)                    : $((text + data)) bytes"
echo "   RAM static (.data+.bss)              : $ram_static bytes"
echo "   RAM stack reserved (.stack)          : $stack bytes (high-water: printed by the image at exit)"
echo "   RAM total reserved (data+bss)        : $((data + bss)) bytes (Berkeley; includes .stack)"

traps=$(awk '$3 ~ /^__wrap_/ {print $3}' <<<"$syms" | sort | tr '\n' ' ')
echo "== $name: allocation traps linked (allowed): ${traps:-none}"
if [ -n "$OBJDUMP" ] && [ -n "$traps" ]; then
  # Functions whose code calls a trap (direct bl/b.w only). References, not executions.
  "$OBJDUMP" -d --no-show-raw-insn "$elf" 2>/dev/null | awk '
    /^[0-9a-f]+ <[^>]+>:$/ { fn = $2; gsub(/[<>:]/, "", fn); next }
    /[ \t](bl|b\.w|b)[ \t]+[0-9a-f]+ <(__wrap_[A-Za-z_]+|_Zn[wa][jm][A-Za-z_0-9]*)>/ {
      t = $NF; gsub(/[<>]/, "", t)
      if (t ~ /^_Zn[wa][jm]Pv$/) next  # placement new: no allocation
      if (fn !~ /^__wrap_|^_Zn[wa]|^_Zd[la]/) print fn " -> " t }' |
    sort -u | c++filt 2>/dev/null | sed 's/^/   reference: /' | head -n 40
fi

if [ ${#bad[@]} -gt 0 ]; then
  echo "== $name: FAILED: heap or exception machinery is linked into a bare-metal image:" >&2
  for b in "${bad[@]}"; do
    sym=${b%% *}
    echo "   FORBIDDEN: $b  $(c++filt "$sym" 2>/dev/null)" >&2
  done
  echo "   (find who pulls a symbol in: the linker map $elf.map, or link with -Wl,--trace-symbol=NAME)" >&2
  if [ $delete_on_failure -eq 1 ]; then
    rm -f "$elf"
    echo "   deleted $elf" >&2
  fi
  exit 1
fi
echo "== $name: OK: no real allocator, no exception machinery"
exit 0
