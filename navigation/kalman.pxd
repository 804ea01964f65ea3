# C types for the compiled build of kalman.py (Cython's augmenting .pxd; see fmus/packaging/compile.py).
cimport cython


@cython.locals(n=Py_ssize_t, m=Py_ssize_t, p=Py_ssize_t, i=Py_ssize_t, j=Py_ssize_t, k=Py_ssize_t, s=double,
               row=list, column=list, new=list, product=list)
cpdef list matmul(list a, list b)


@cython.locals(n=Py_ssize_t, m=Py_ssize_t, i=Py_ssize_t, j=Py_ssize_t, row=list, column=list, result=list)
cpdef list transpose(list a)


@cython.locals(i=Py_ssize_t, j=Py_ssize_t, ra=list, rb=list, row=list, total=list)
cpdef list add(list a, list b)
