import casadi as ca, time, os, signal, threading
n=2000
x = ca.SX.sym("x", n)
f = ca.sumsqr(x[1:] - x[:-1] ** 2) + ca.sumsqr(1 - x) + ca.sum1(ca.exp(ca.sin(3 * x)))
g = ca.sin(x[1:]) * x[:-1] - 0.1
solver = ca.nlpsol("s", "sqpmethod", {"x": x, "f": f, "g": g},
                   {"qpsol": "osqp", "max_iter": 100000, "tol_pr": 1e-30, "tol_du": 1e-30, "print_time": False,
                    "print_header": False, "print_iteration": False, "print_status": False, "convexify_strategy": "eigen-reflect",
                    "qpsol_options": {"osqp": {"verbose": False, "max_iter": 200000, "eps_abs": 1e-14,
                                               "eps_rel": 1e-14}, "error_on_fail": False},
                    "error_on_fail": False})
import sys
if len(sys.argv) > 1: threading.Timer(float(sys.argv[1]), os.kill, (os.getpid(), signal.SIGINT)).start()
t=time.time()
try:
    r = solver(x0=0.5, lbg=-ca.inf, ubg=0); print("returned", solver.stats()["return_status"], solver.stats()["iter_count"], time.time()-t)
except KeyboardInterrupt: print("KI", time.time()-t)
except Exception as e: print("exc", str(e)[-300:], time.time()-t)
