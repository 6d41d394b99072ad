#ifndef FMIREACH_PTHREAD_H
#define FMIREACH_PTHREAD_H
typedef unsigned long pthread_t;
typedef struct { long opaque[5]; } pthread_mutex_t;
typedef struct { long opaque[6]; } pthread_cond_t;
typedef struct { long opaque[7]; } pthread_attr_t;
typedef unsigned int pthread_key_t;
typedef int pthread_once_t;
int pthread_mutex_lock(pthread_mutex_t *); int pthread_mutex_unlock(pthread_mutex_t *);
void *pthread_getspecific(pthread_key_t); int pthread_setspecific(pthread_key_t, const void *);
#endif
