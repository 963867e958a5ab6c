// Clang's thread-safety annotations (-Wthread-safety), in the manner of
// leveldb's port/thread_annotations.h: they document which mutex guards
// what, and Clang checks them where its analysis applies. Other compilers
// see nothing.
#ifndef KINESPHERE_UTIL_THREAD_ANNOTATIONS_H_
#define KINESPHERE_UTIL_THREAD_ANNOTATIONS_H_

#if defined(__clang__)
#define KINESPHERE_THREAD_ANNOTATION(x) __attribute__((x))
#else
#define KINESPHERE_THREAD_ANNOTATION(x)
#endif

// The member is read and written only with `mu` held.
#define GUARDED_BY(mu) KINESPHERE_THREAD_ANNOTATION(guarded_by(mu))
// The function is called only with the mutexes held.
#define EXCLUSIVE_LOCKS_REQUIRED(...) \
  KINESPHERE_THREAD_ANNOTATION(exclusive_locks_required(__VA_ARGS__))
// The function is called only without the mutexes held (it takes them).
#define LOCKS_EXCLUDED(...) \
  KINESPHERE_THREAD_ANNOTATION(locks_excluded(__VA_ARGS__))
// `mu` is taken after `other` when both are held.
#define ACQUIRED_AFTER(...) \
  KINESPHERE_THREAD_ANNOTATION(acquired_after(__VA_ARGS__))

#endif  // KINESPHERE_UTIL_THREAD_ANNOTATIONS_H_
