-- binc.lua: a Wireshark dissector for binc's private OLSR messages (types
-- 128-135: BEACON, BINC HELLO, C-HELLO, CMN, HTC, CLUSTER_STATE, CIA).
--
-- Wireshark's own OLSR dissector keeps the packet and message headers and
-- shows these bodies as opaque data; this post-dissector walks the same
-- OLSR packet (UDP port 698) and adds a "BINC" tree with every field of
-- every private message, named and with units, routing and control data
-- grouped as in docs/messages.md (the layouts are the code's).
--
--   tshark -X lua_script:tools/wireshark/binc.lua -r run.pcap -V
--   tshark -X lua_script:tools/wireshark/binc.lua -r run.pcap -Y 'binc.cmn.rank == 1'
--
-- Install for Wireshark: copy this file into ~/.local/lib/wireshark/plugins/.
-- Field names: binc.msg.* (header), binc.hello.*, binc.chello.*, binc.cmn.*,
-- binc.htc.*, binc.cs.* (CLUSTER_STATE), binc.cia.*, binc.beacon.*; a body
-- shorter than its counts say gets the expert info binc.malformed.

local binc = Proto("binc", "BINC (binc's OLSR private messages)")

local NAMES = {
  [128] = "BEACON", [129] = "BINC HELLO", [131] = "C-HELLO", [132] = "CMN",
  [133] = "HTC", [134] = "CLUSTER_STATE", [135] = "CIA",
}
local LINK_TYPES = { [0] = "UNSPEC", [1] = "ASYM", [2] = "SYM", [3] = "LOST" }
local NEIGH_TYPES = { [0] = "NOT", [1] = "SYM", [2] = "MPR" }

local f = binc.fields
local function u8(name, desc, vals) local p = ProtoField.uint8("binc." .. name, desc, base.DEC, vals); f[name] = p; return p end
local function u16(name, desc) local p = ProtoField.uint16("binc." .. name, desc, base.DEC); f[name] = p; return p end
local function ip(name, desc) local p = ProtoField.ipv4("binc." .. name, desc); f[name] = p; return p end
local function fl(name, desc) local p = ProtoField.float("binc." .. name, desc); f[name] = p; return p end
local function hx(name, desc, mask) local p = ProtoField.uint8("binc." .. name, desc, base.HEX, nil, mask); f[name] = p; return p end

local F = {
  type = u8("msg.type", "Message type", NAMES),
  orig = ip("msg.originator", "Originator"),
  seq = u16("msg.seq", "Message sequence number"),
  ttl = u8("msg.ttl", "Time to live"),
  hops = u8("msg.hops", "Hop count"),
  -- BEACON
  b_px = fl("beacon.pos_x", "Position x (m)"), b_py = fl("beacon.pos_y", "Position y (m)"),
  b_vx = fl("beacon.vel_x", "Velocity x (m/s)"), b_vy = fl("beacon.vel_y", "Velocity y (m/s)"),
  -- BINC HELLO
  h_deg = u16("hello.degree", "Connectivity degree"),
  h_clustered = hx("hello.clustered", "Clustered", 0x01), h_head = hx("hello.is_head", "Head", 0x02),
  h_round = u8("hello.round", "Clustering round"), h_will = u8("hello.willingness", "Willingness"),
  h_hops = u8("hello.hops_to_head", "Hops to the head (255 unknown)"),
  h_level = u8("hello.social_level", "Social level (hops from the leader; 255 unassigned)"),
  h_headid = ip("hello.head", "Head"), h_leader = ip("hello.leader", "Leader"),
  h_vseq = u16("hello.velocity_seq", "Velocity identification sequence number"),
  h_fseq = u16("hello.followed_seq", "Followed group's sequence number"),
  h_fhead = ip("hello.followed_head", "Followed group's head"),
  h_px = fl("hello.pos_x", "Position x (m)"), h_py = fl("hello.pos_y", "Position y (m)"),
  h_vx = fl("hello.vel_x", "Velocity x (m/s)"), h_vy = fl("hello.vel_y", "Velocity y (m/s)"),
  h_k = u16("hello.neighbours", "Neighbour entries"),
  n_addr = ip("hello.nb.addr", "Neighbour"),
  n_ltype = hx("hello.nb.link_type", "Link type", 0x03), n_ntype = hx("hello.nb.neighbour_type", "Neighbour type", 0x0c),
  n_clustered = hx("hello.nb.clustered", "Clustered", 0x01), n_head = hx("hello.nb.is_head", "Head", 0x02),
  n_same = hx("hello.nb.same_cluster", "In the sender's cluster", 0x04),
  n_deg = u16("hello.nb.degree", "Neighbour's degree"),
  n_px = fl("hello.nb.pos_x", "Last reported position x (m)"), n_py = fl("hello.nb.pos_y", "Last reported position y (m)"),
  -- C-HELLO
  c_cx = fl("chello.centre_x", "Group centre x (m)"), c_cy = fl("chello.centre_y", "Group centre y (m)"),
  c_r = fl("chello.radius", "Equivalent radius (m)"),
  c_vx = fl("chello.vel_x", "Group velocity x (m/s)"), c_vy = fl("chello.vel_y", "Group velocity y (m/s)"),
  c_leader = ip("chello.leader", "Leader"), c_vseq = u16("chello.velocity_seq", "Velocity identification sequence number"),
  c_fseq = u16("chello.followed_seq", "Followed group's sequence number"), c_fhead = ip("chello.followed_head", "Followed group's head"),
  c_deg = u16("chello.degree", "Head's short-channel degree"), c_size = u16("chello.group_size", "UAVs in the group"),
  c_g = u16("chello.groups", "Group entries"),
  g_head = ip("chello.gr.head", "Head"), g_link = hx("chello.gr.link_code", "Long-channel link code", nil),
  g_size = u16("chello.gr.size", "Group size"),
  g_cx = fl("chello.gr.centre_x", "Group centre x (m)"), g_cy = fl("chello.gr.centre_y", "Group centre y (m)"),
  g_r = fl("chello.gr.radius", "Equivalent radius (m)"),
  g_vx = fl("chello.gr.vel_x", "Group velocity x (m/s)"), g_vy = fl("chello.gr.vel_y", "Group velocity y (m/s)"),
  -- CMN
  m_fx = fl("cmn.force_x", "Group force x (m/s^2)"), m_fy = fl("cmn.force_y", "Group force y (m/s^2)"),
  m_deg = u16("cmn.degree", "Head's degree"), m_round = u8("cmn.round", "Round of the head's election"),
  m_m = u16("cmn.members", "Members"),
  m_id = ip("cmn.member", "Member"), m_hops = u8("cmn.hops", "Hops from the head"),
  m_rank = u8("cmn.rank", "Social rank (hops from the leader; 255 unassigned)"),
  -- HTC
  t_ansn = u16("htc.ansn", "ANSN"), t_h = u16("htc.heads", "Advertised heads"), t_m = u16("htc.members", "Members"),
  t_head = ip("htc.head", "Advertised head"), t_member = ip("htc.member", "Member"),
  -- CLUSTER_STATE
  s_deg = u16("cs.degree", "Connectivity degree"),
  s_clustered = hx("cs.clustered", "Clustered", 0x01), s_head = hx("cs.is_head", "Head", 0x02),
  s_round = u8("cs.round", "Clustering round"), s_hops = u8("cs.hops_to_head", "Hops to the head (255 unknown)"),
  s_headid = ip("cs.head", "Head"), s_k = u16("cs.neighbours", "Symmetric neighbours"),
  s_addr = ip("cs.nb.addr", "Symmetric neighbour"), s_flags = hx("cs.nb.flags", "Flags", nil),
  s_ndeg = u16("cs.nb.degree", "Neighbour's degree"),
  -- CIA
  a_deg = u16("cia.degree", "Head's degree"), a_round = u8("cia.round", "Round of the head's election"),
  a_m = u16("cia.members", "Members"), a_id = ip("cia.member", "Member"), a_hops = u8("cia.hops", "Hops from the head"),
}

local e_short = ProtoExpert.new("binc.malformed", "Malformed BINC message body", expert.group.MALFORMED, expert.severity.ERROR)
binc.experts = { e_short }

local function group(tree, range, label) return tree:add(binc, range, label) end

-- Each body dissector returns the bytes it needs (or nil when it fits).
local function pos(tree, r, o, fx, fy) tree:add(fx, r(o, 4)); tree:add(fy, r(o + 4, 4)) end

local BODY = {}
BODY[128] = function(t, r)
  if r:len() < 16 then return 16 end
  local c = group(t, r(0, 16), "Control")
  pos(c, r, 0, F.b_px, F.b_py); pos(c, r, 8, F.b_vx, F.b_vy)
end
BODY[129] = function(t, r)
  if r:len() < 44 then return 44 end
  local k = r(40, 2):uint()
  if r:len() < 44 + 16 * k then return 44 + 16 * k end
  local rt = group(t, r(0, 44), "Routing")
  rt:add(F.h_deg, r(0, 2)); rt:add(F.h_clustered, r(2, 1)); rt:add(F.h_head, r(2, 1)); rt:add(F.h_round, r(3, 1))
  rt:add(F.h_will, r(4, 1)); rt:add(F.h_hops, r(5, 1)); rt:add(F.h_headid, r(8, 4)); rt:add(F.h_k, r(40, 2))
  local ct = group(t, r(6, 34), "Control")
  ct:add(F.h_level, r(6, 1)); ct:add(F.h_leader, r(12, 4)); ct:add(F.h_vseq, r(16, 2)); ct:add(F.h_fseq, r(18, 2))
  ct:add(F.h_fhead, r(20, 4)); pos(ct, r, 24, F.h_px, F.h_py); pos(ct, r, 32, F.h_vx, F.h_vy)
  for i = 0, k - 1 do
    local o = 44 + 16 * i
    local n = t:add(binc, r(o, 16), "Neighbour " .. tostring(r(o, 4):ipv4()))
    n:add(F.n_addr, r(o, 4)); n:add(F.n_ltype, r(o + 4, 1)); n:add(F.n_ntype, r(o + 4, 1))
    n:add(F.n_clustered, r(o + 5, 1)); n:add(F.n_head, r(o + 5, 1)); n:add(F.n_same, r(o + 5, 1))
    n:add(F.n_deg, r(o + 6, 2)); pos(n, r, o + 8, F.n_px, F.n_py)
  end
end
BODY[131] = function(t, r)
  if r:len() < 40 then return 40 end
  local g = r(36, 2):uint()
  if r:len() < 40 + 28 * g then return 40 + 28 * g end
  local ct = group(t, r(0, 32), "Control")
  pos(ct, r, 0, F.c_cx, F.c_cy); ct:add(F.c_r, r(8, 4)); pos(ct, r, 12, F.c_vx, F.c_vy)
  ct:add(F.c_leader, r(20, 4)); ct:add(F.c_vseq, r(24, 2)); ct:add(F.c_fseq, r(26, 2)); ct:add(F.c_fhead, r(28, 4))
  local rt = group(t, r(32, 8), "Routing")
  rt:add(F.c_deg, r(32, 2)); rt:add(F.c_size, r(34, 2)); rt:add(F.c_g, r(36, 2))
  for i = 0, g - 1 do
    local o = 40 + 28 * i
    local n = t:add(binc, r(o, 28), "Group of head " .. tostring(r(o, 4):ipv4()))
    n:add(F.g_head, r(o, 4)); n:add(F.g_link, r(o + 4, 1)); n:add(F.g_size, r(o + 6, 2))
    pos(n, r, o + 8, F.g_cx, F.g_cy); n:add(F.g_r, r(o + 16, 4)); pos(n, r, o + 20, F.g_vx, F.g_vy)
  end
end
BODY[132] = function(t, r)
  if r:len() < 16 then return 16 end
  local m = r(12, 2):uint()
  if r:len() < 16 + 8 * m then return 16 + 8 * m end
  local ct = group(t, r(0, 8), "Control")
  pos(ct, r, 0, F.m_fx, F.m_fy)
  local rt = group(t, r(8, 8), "Routing")
  rt:add(F.m_deg, r(8, 2)); rt:add(F.m_round, r(10, 1)); rt:add(F.m_m, r(12, 2))
  for i = 0, m - 1 do
    local o = 16 + 8 * i
    local n = t:add(binc, r(o, 8), "Member " .. tostring(r(o, 4):ipv4()))
    n:add(F.m_id, r(o, 4)); n:add(F.m_hops, r(o + 4, 1)); n:add(F.m_rank, r(o + 5, 1))
  end
end
BODY[133] = function(t, r)
  if r:len() < 8 then return 8 end
  local h, m = r(2, 2):uint(), r(4, 2):uint()
  if r:len() < 8 + 4 * (h + m) then return 8 + 4 * (h + m) end
  local rt = group(t, r, "Routing")
  rt:add(F.t_ansn, r(0, 2)); rt:add(F.t_h, r(2, 2)); rt:add(F.t_m, r(4, 2))
  for i = 0, h - 1 do rt:add(F.t_head, r(8 + 4 * i, 4)) end
  for i = 0, m - 1 do rt:add(F.t_member, r(8 + 4 * (h + i), 4)) end
end
BODY[134] = function(t, r)
  if r:len() < 16 then return 16 end
  local k = r(12, 2):uint()
  if r:len() < 16 + 8 * k then return 16 + 8 * k end
  local rt = group(t, r, "Routing")
  rt:add(F.s_deg, r(0, 2)); rt:add(F.s_clustered, r(2, 1)); rt:add(F.s_head, r(2, 1)); rt:add(F.s_round, r(3, 1))
  rt:add(F.s_hops, r(4, 1)); rt:add(F.s_headid, r(8, 4)); rt:add(F.s_k, r(12, 2))
  for i = 0, k - 1 do
    local o = 16 + 8 * i
    local n = rt:add(binc, r(o, 8), "Neighbour " .. tostring(r(o, 4):ipv4()))
    n:add(F.s_addr, r(o, 4)); n:add(F.s_flags, r(o + 4, 1)); n:add(F.s_ndeg, r(o + 6, 2))
  end
end
BODY[135] = function(t, r)
  if r:len() < 8 then return 8 end
  local m = r(4, 2):uint()
  if r:len() < 8 + 8 * m then return 8 + 8 * m end
  local rt = group(t, r, "Routing")
  rt:add(F.a_deg, r(0, 2)); rt:add(F.a_round, r(2, 1)); rt:add(F.a_m, r(4, 2))
  for i = 0, m - 1 do
    local o = 8 + 8 * i
    local n = rt:add(binc, r(o, 8), "Member " .. tostring(r(o, 4):ipv4()))
    n:add(F.a_id, r(o, 4)); n:add(F.a_hops, r(o + 4, 1))
  end
end

local udp_src = Field.new("udp.srcport")
local udp_dst = Field.new("udp.dstport")

function binc.dissector(tvb, pinfo, tree)
  local srcs, dsts = { udp_src() }, { udp_dst() }
  for i, s in ipairs(srcs) do
    local d = dsts[i]
    if s.value == 698 or (d and d.value == 698) then
      local start = s.offset + 8
      local len = tvb:len() - start
      if len >= 4 then
        local plen = math.min(tvb(start, 2):uint(), len)
        local o = start + 4
        local root = nil
        while o + 12 <= start + plen do
          local mtype, msize = tvb(o, 1):uint(), tvb(o + 2, 2):uint()
          if msize < 12 then break end
          local body = BODY[mtype]
          if body then
            root = root or tree:add(binc, tvb(start, plen))
            local avail = math.min(msize, start + plen - o)
            local m = root:add(binc, tvb(o, avail), NAMES[mtype] .. " from " .. tostring(tvb(o + 4, 4):ipv4()))
            m:add(F.type, tvb(o, 1)); m:add(F.orig, tvb(o + 4, 4)); m:add(F.ttl, tvb(o + 8, 1))
            m:add(F.hops, tvb(o + 9, 1)); m:add(F.seq, tvb(o + 10, 2))
            local need = nil
            if avail > 12 then need = body(m, tvb(o + 12, avail - 12)) else need = 1 end
            if need then
              m:add_proto_expert_info(e_short, string.format("%s body of %d bytes, needs %d", NAMES[mtype], avail - 12, need))
            end
          end
          o = o + msize
        end
      end
    end
  end
end

register_postdissector(binc)
