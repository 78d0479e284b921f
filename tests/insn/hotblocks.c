/* Hot translation blocks of a program under qemu user mode (qemu 7.2, plugin API version 1):
 * every block's start address, length in instructions and executions, written at exit to
 * $HOTBLOCKS_OUT (default hotblocks.txt), most instructions first. tests/insn/hot-aarch64.sh
 * builds it, runs sf_insn_per_frame under it and names the functions.
 * The plugin API's few declarations are spelled out here (Debian ships no qemu-plugin.h). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

typedef uint64_t qemu_plugin_id_t;
struct qemu_plugin_tb;
typedef struct qemu_info_t qemu_info_t;
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*tb_trans_cb)(qemu_plugin_id_t, struct qemu_plugin_tb *);
typedef void (*udata_cb)(qemu_plugin_id_t, void *);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t, tb_trans_cb);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *);
uint64_t qemu_plugin_tb_vaddr(const struct qemu_plugin_tb *);
void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb *, enum qemu_plugin_op, void *, uint64_t);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t, udata_cb, void *);

__attribute__((visibility("default"))) int qemu_plugin_version = 1;

struct block { uint64_t vaddr, insns, count; };
static struct block *blocks;
static size_t used, capacity = 1u << 22; /* translations, retranslations included */

static void on_translate(qemu_plugin_id_t id, struct qemu_plugin_tb *tb) {
  (void)id;
  if (used == capacity) return; /* counted as lost in the output's first line */
  struct block *b = &blocks[used++];
  b->vaddr = qemu_plugin_tb_vaddr(tb);
  b->insns = qemu_plugin_tb_n_insns(tb);
  b->count = 0;
  qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &b->count, 1);
}

static int by_instructions(const void *a, const void *b) {
  const struct block *x = a, *y = b;
  const uint64_t u = x->insns * x->count, v = y->insns * y->count;
  return u < v ? 1 : u > v ? -1 : 0;
}

static void write_blocks(qemu_plugin_id_t id, void *unused) {
  (void)id;
  (void)unused;
  uint64_t total = 0;
  for (size_t i = 0; i < used; ++i) total += blocks[i].insns * blocks[i].count;
  qsort(blocks, used, sizeof *blocks, by_instructions);
  const char *path = getenv("HOTBLOCKS_OUT") ? getenv("HOTBLOCKS_OUT") : "hotblocks.txt";
  FILE *out = fopen(path, "w");
  if (out == NULL) {
    fprintf(stderr, "hotblocks: cannot write %s\n", path);
    return;
  }
  fprintf(out, "total %llu blocks %zu full %d\n", (unsigned long long)total, used, used == capacity);
  for (size_t i = 0; i < used; ++i)
    if (blocks[i].count != 0)
      fprintf(out, "%llx %llu %llu\n", (unsigned long long)blocks[i].vaddr, (unsigned long long)blocks[i].insns,
              (unsigned long long)blocks[i].count);
  fclose(out);
}

__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info,
                                                               int argc, char **argv) {
  (void)info;
  (void)argc;
  (void)argv;
  blocks = calloc(capacity, sizeof *blocks);
  if (blocks == NULL) return -1;
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
  qemu_plugin_register_atexit_cb(id, write_blocks, NULL);
  return 0;
}
