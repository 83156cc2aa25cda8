/* Floating point as the Python core computes it: every operation rounded on its
   own, no fused multiply-add. The build also passes -ffp-contract=off; this
   pragma keeps compilers that contract by default (clang) from fusing when the
   packed sources are compiled elsewhere. */
#ifndef RV_NUMERICS_H
#define RV_NUMERICS_H

#if defined(__clang__)
#pragma STDC FP_CONTRACT OFF
#elif defined(_MSC_VER)
#pragma fp_contract(off)
#endif

#endif
