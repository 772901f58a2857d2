function rms = ss_simulate(file)
  % Simulates a servolab state-space controller file (<initials>ss.m) on its own design model
  % over the brief's 126-point reference, with the +-4 V limit, and returns the RMS error in
  % counts. Written from docs/domain.md's Part II equations, independently of servolab; used by
  % crates/servolab/tests/statespace_octave.rs (GNU Octave 7). Usage:
  %   addpath('tools/oracles'); printf('%.17g\n', ss_simulate('gpsss.m'))
  run(file);
  if ~exist('Ki', 'var'), Ki = []; end
  if ~exist('friction', 'var'), friction = 0; end
  [r, rdot] = reference_trajectory(T);
  n = rows(Phi);
  N = numel(r);
  xr = [Nx * r + Nv * rdot, Nx * r(end)];
  x = zeros(n, 1); xhat = zeros(n, 1); xi = 0;
  e_prev = 0; v_prev = 0; u_prev = 0; y_prev = 0;
  if strcmp(estimator, 'reduced')
    Ti = inv(Tr); Pr = Tr * Phi * Ti; Gr = Tr * Gam; xb = zeros(n - 1, 1);
  end
  err = zeros(1, N);
  for k = 1:N
    y = H * x;
    switch estimator
      case 'none'
        xhat = x;
      case 'prediction'
        if k > 1
          xhat = Phi * xhat + Gam * u_prev + L * (y_prev - H * xhat);
        end
      case 'current'
        if k > 1
          xbar = Phi * xhat + Gam * u_prev;
        else
          xbar = xhat;
        end
        xhat = xbar + L * (y - H * xbar);
      case 'reduced'
        if k > 1
          meas = y - Pr(1, 1) * y_prev - Gr(1) * u_prev - Pr(1, 2:end) * xb;
          xb = Pr(2:end, 2:end) * xb + Pr(2:end, 1) * y_prev + Gr(2:end) * u_prev + L * meas;
        end
        xhat = Ti * [y; xb];
    end
    if ~isempty(Ki)
      if k > 1
        if v_prev == u_prev || strcmp(antiwindup, 'none')
          xi = xi + e_prev;
        end
      end
      e_prev = y - r(k);
    end
    if strcmp(feedforward, 'nbar') && ~isempty(Ki)
      v = -K * xhat;  % with integral action the reference enters through the integrator
    elseif strcmp(feedforward, 'nbar')
      v = Nbar * r(k) - K * xhat;
    else
      d = xr(:, k + 1) - Phi * xr(:, k);
      uff = (Gam' * d) / (Gam' * Gam);
      v = uff - K * (xhat - xr(:, k));
    end
    v = v + friction * sign(rdot(k));
    if ~isempty(Ki)
      v = v - Ki * xi;
    end
    u = max(-4, min(4, v));
    err(k) = r(k) - y;
    x = Phi * x + Gam * u;
    v_prev = v; u_prev = u; y_prev = y;
  end
  rms = sqrt(sum(err .^ 2) / N);
end

function [r, rdot] = reference_trajectory(T)
  % docs/domain.md: cubic segments 0 -> 1000 (1 s), 1000 -> -1000 (2 s), -1000 -> 0 (1 s), hold 1 s.
  r = 0; rdot = 0; pos = 0;
  targets = [1000, -1000, 0, 0]; durations = [1, 2, 1, 1];
  for s = 1:4
    d = targets(s) - pos; tf = durations(s);
    a2 = 3 * d / tf ^ 2; a3 = -2 * d / tf ^ 3;
    steps = round(tf / T);
    for j = 1:steps
      t = j * T;
      if j == steps
        r(end + 1) = targets(s); rdot(end + 1) = 0;
      else
        r(end + 1) = pos + a2 * t ^ 2 + a3 * t ^ 3; rdot(end + 1) = 2 * a2 * t + 3 * a3 * t ^ 2;
      end
    end
    pos = targets(s);
  end
end
