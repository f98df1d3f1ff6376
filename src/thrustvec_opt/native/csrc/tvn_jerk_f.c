/* The jerk stage's structured interior point with actuator-force rows (thrustvec_opt.planning.structured,
 * forces=True): tvn_jerk.c with two more rows per node, |A s_ddot + B s_dot^2 + C s_dot + D| <= f_max
 * per axis (the coefficients at the node's Taylor centre are node parameters 16-23, the per-node
 * limit f_max x scale parameters 24-25), and its own entry point tvn_jerk_ipm_f. A translation unit
 * of its own: the static helpers of the two variants do not meet. */
#define TVJ_NR 16
#define TVJ_NQ 26
#define TVJ_NODE tvn_jnodef
#define TVJ_NODEG tvn_jnodefg
#define TVJ_ENTRY tvn_jerk_ipm_f
#include "tvn_jerk.c"
