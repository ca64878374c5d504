!---------------------------------------------------------------------------
! sleigh.f90 : AUTO-07p equation file for the forced dissipative Chaplygin
! sleigh of swimopt (swimopt/_symbolic.py: velocity_rhs, sleigh_functions).
!
! The forced velocity system (u_x, omega), made autonomous by AUTO's usual
! appended oscillator (demo frc):
!
!   U(1) = u_x, U(2) = omega,
!   U(3) = X,  U(4) = Y,  X' = X + Omega Y - X (X^2+Y^2)
!                         Y' = -Omega X + Y - Y (X^2+Y^2)
!   whose attracting orbit is X = sin(Omega t), Y = cos(Omega t).
!
!   du_x/dt   = b omega^2 + omega u_y - (c/m) u_x
!   domega/dt = (tau - m b omega u_x - m b du_y/dt) / alpha,  alpha = I + m b^2
!   tau = A cos(Omega t) = A Y,
!   u_y = A_y sin(Omega t) + B_y cos(Omega t) = A_y X + B_y Y,
!   du_y/dt = Omega (A_y cos - B_y sin) = Omega (A_y Y - B_y X).
!
! Parameters:
!   PAR(1) = A      torque amplitude
!   PAR(2) = Omega  forcing (and slip) frequency
!   PAR(3) = A_y    slip sine amplitude
!   PAR(4) = B_y    slip cosine amplitude
!   PAR(5) = m, PAR(6) = b, PAR(7) = c, PAR(8) = I (moment about the centre of mass)
!   PAR(11) = period T (= 2 pi / Omega on the solutions)
!   PAR(25) = mean u_x over a period   (PVLS output, "mean speed" u_c)
!   PAR(26) = mean omega over a period (PVLS output, "turning rate")
!   PAR(27) = max u_x, PAR(28) = min u_x (PVLS outputs)
!   PAR(29..36) = Re, Im of the Floquet multipliers 1..4 in AUTO's order
!                 (PVLS outputs; multiplier 1 is the trivial +1)
!---------------------------------------------------------------------------

SUBROUTINE FUNC(NDIM,U,ICP,PAR,IJAC,F,DFDU,DFDP)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM, ICP(*), IJAC
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(OUT) :: F(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: DFDU(NDIM,NDIM), DFDP(NDIM,*)

  DOUBLE PRECISION :: A, W, AY, BY, M, B, C, XI, ALPHA
  DOUBLE PRECISION :: UX, OM, X, Y, R2, UY, DUY

  A = PAR(1); W = PAR(2); AY = PAR(3); BY = PAR(4)
  M = PAR(5); B = PAR(6); C = PAR(7); XI = PAR(8)
  ALPHA = XI + M*B*B

  UX = U(1); OM = U(2); X = U(3); Y = U(4)
  R2 = X*X + Y*Y
  UY = AY*X + BY*Y
  DUY = W*(AY*Y - BY*X)

  F(1) = B*OM**2 + OM*UY - (C/M)*UX
  F(2) = (A*Y - M*B*OM*UX - M*B*DUY)/ALPHA
  F(3) = X + W*Y - X*R2
  F(4) = -W*X + Y - Y*R2

  IF (IJAC == 0) RETURN

  DFDU(1,1) = -C/M
  DFDU(1,2) = 2*B*OM + UY
  DFDU(1,3) = OM*AY
  DFDU(1,4) = OM*BY

  DFDU(2,1) = -M*B*OM/ALPHA
  DFDU(2,2) = -M*B*UX/ALPHA
  DFDU(2,3) = M*B*W*BY/ALPHA
  DFDU(2,4) = (A - M*B*W*AY)/ALPHA

  DFDU(3,1) = 0d0
  DFDU(3,2) = 0d0
  DFDU(3,3) = 1d0 - R2 - 2*X*X
  DFDU(3,4) = W - 2*X*Y

  DFDU(4,1) = 0d0
  DFDU(4,2) = 0d0
  DFDU(4,3) = -W - 2*X*Y
  DFDU(4,4) = 1d0 - R2 - 2*Y*Y

  IF (IJAC == 1) RETURN

  DFDP(1:4,1:8) = 0d0
  ! A
  DFDP(2,1) = Y/ALPHA
  ! Omega
  DFDP(2,2) = -M*B*(AY*Y - BY*X)/ALPHA
  DFDP(3,2) = Y
  DFDP(4,2) = -X
  ! A_y, B_y
  DFDP(1,3) = OM*X
  DFDP(1,4) = OM*Y
  DFDP(2,3) = -M*B*W*Y/ALPHA
  DFDP(2,4) = M*B*W*X/ALPHA
  ! m
  DFDP(1,5) = C*UX/(M*M)
  DFDP(2,5) = (-B*OM*UX - B*DUY)/ALPHA - F(2)*B*B/ALPHA
  ! b
  DFDP(1,6) = OM**2
  DFDP(2,6) = (-M*OM*UX - M*DUY)/ALPHA - F(2)*2*M*B/ALPHA
  ! c
  DFDP(1,7) = -UX/M
  ! I
  DFDP(2,8) = -F(2)/ALPHA

END SUBROUTINE FUNC

SUBROUTINE STPNT(NDIM,U,PAR,T)
  ! Only the parameters: the starting orbit is read from the data file
  ! (constant dat='...'), made by make_start.py.
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(INOUT) :: U(NDIM), PAR(*)
  DOUBLE PRECISION, INTENT(IN) :: T
  DOUBLE PRECISION, PARAMETER :: PI = 3.14159265358979323846d0

  PAR(1) = 1d0      ! A
  PAR(2) = 1d0      ! Omega
  PAR(3) = 0.03d0   ! A_y (Fig. 2c slip)
  PAR(4) = 0.03d0   ! B_y
  PAR(5) = 1d0      ! m
  PAR(6) = 1d0      ! b
  PAR(7) = 0.5d0    ! c
  PAR(8) = 1d0      ! I
  PAR(11) = 2*PI/PAR(2)
END SUBROUTINE STPNT

SUBROUTINE BCND
END SUBROUTINE BCND

SUBROUTINE ICND
END SUBROUTINE ICND

SUBROUTINE FOPT
END SUBROUTINE FOPT

SUBROUTINE PVLS(NDIM,U,PAR)
  IMPLICIT NONE
  INTEGER, INTENT(IN) :: NDIM
  DOUBLE PRECISION, INTENT(IN) :: U(NDIM)
  DOUBLE PRECISION, INTENT(INOUT) :: PAR(*)
  DOUBLE PRECISION, EXTERNAL :: GETP
  INTEGER :: I
  ! AUTO's time is scaled to [0,1]: the integral is the mean over a period
  PAR(25) = GETP('INT',1,U)
  PAR(26) = GETP('INT',2,U)
  PAR(27) = GETP('MAX',1,U)
  PAR(28) = GETP('MIN',1,U)
  ! the Floquet multipliers in AUTO's order (multiplier 1 is the trivial one, the
  ! closest to +1): PAR(29+2(i-1)) = Re mu_i, PAR(30+2(i-1)) = Im mu_i, i = 1..4
  DO I = 1, MIN(NDIM, 4)
     PAR(27 + 2*I) = GETP('EIG', 2*I - 1, U)
     PAR(28 + 2*I) = GETP('EIG', 2*I, U)
  END DO
END SUBROUTINE PVLS
