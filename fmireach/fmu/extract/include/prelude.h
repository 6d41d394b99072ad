/* Forced first include of every translation unit fmireach parses: GNU and
   compiler-specific syntax that pycparser does not accept is defined away. The
   interpreter gives meaning to names, never to these annotations. */
#define __attribute__(x)
#define __attribute(x)
#define __declspec(x)
#define __extension__
#define __inline inline
#define __inline__ inline
#define __forceinline inline
#define __restrict
#define __restrict__
#define __asm__(x)
#define __asm(x)
#define __volatile__
#define __const const
#define __signed__ signed
#define __builtin_expect(e, c) (e)
#define __builtin_va_list char *
#define __typeof__(x) int
#define _Noreturn
#define __thread
#define _Thread_local
