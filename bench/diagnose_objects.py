#!/usr/bin/env python3
"""Per-object diagnosis of a batch on a synthetic dataset (one with truth.json per scene).

Usage: bench/diagnose_objects.py <dataset> <batch out> [scene ...] [--all]

For every evaluated step (k >= 1) and every dynamic GT object: the truth's change (truth.json), the
engine's (the step record), its points, its IoU with the same uid in the prediction (equivalent ids of the
step's equivalence file count as the same), and the three ids that took most of its points (1024 = none).
Prints the objects that went wrong (IoU < 0.8, or a change the truth does not have, or the other way round;
--all: every object), the engine's new objects with the GT instance they took, the truth's removals with
the engine's verdict, and a last line of totals. Pure Python, reads binary little-endian PLY."""
import json, struct, sys, os, collections
def readply(path):
    with open(path,'rb') as f:
        data=f.read()
    end=data.index(b'end_header\n')+len('end_header\n')
    hdr=data[:end].decode().split('\n')
    n=0; props=[]
    for l in hdr:
        t=l.split()
        if not t: continue
        if t[0]=='element' and t[1]=='vertex': n=int(t[2])
        if t[0]=='property': props.append((t[1],t[2]))
    fmt={'float':'f','uchar':'B','int':'i','uint':'I','double':'d','short':'h','ushort':'H','char':'b'}
    rf='<'+''.join(fmt[p[0]] for p in props)
    sz=struct.calcsize(rf)
    names=[p[1] for p in props]
    ci=names.index('instance_idx') if 'instance_idx' in names else None
    cc=names.index('class_idx') if 'class_idx' in names else None
    inst=[];cls=[]
    it=struct.iter_unpack(rf,data[end:end+n*sz])
    for r in it:
        inst.append(r[ci]); cls.append(r[cc])
    return inst,cls
args=[a for a in sys.argv[1:] if a!='--all']
show_all='--all' in sys.argv
if len(args)<2: sys.exit(__doc__)
ds,pred=args[0],args[1]
scenes=[l.strip() for l in open(os.path.join(ds,'scene_list.txt')) if l.strip()]
if len(args)>2: scenes=[s for s in scenes if s in args[2:]]
tot=collections.Counter()
for sc in scenes:
    truth=json.load(open(os.path.join(ds,sc,'truth.json')))
    for st in truth['steps']:
        k=st['k']
        if k==0: continue
        pp=os.path.join(pred,sc,'predictions',f'{sc}_{k}.ply')
        if not os.path.exists(pp): continue
        gi,gc=readply(os.path.join(ds,sc,'gt_segmentation',f'{sc}_{k}.ply'))
        pi,pc=readply(pp)
        rec=json.load(open(os.path.join(pred,sc,'steps',f'{sc}_{k}.json')))
        eng={c['uid']:c for c in rec['changes']}
        tch={c['instance']:c for c in st['changes']}
        eqf=os.path.join(ds,sc,'gt_segmentation',f'{sc}_{k}.txt'); eqs=collections.defaultdict(set)
        if os.path.exists(eqf):
            for l in open(eqf):
                if '|' in l:
                    a,b=l.split('|'); eqs[int(a)]|={int(x) for x in b.split()}
        static={o['instance'] for o in st['objects'] if o['static']}
        gsz=collections.Counter(gi); psz=collections.Counter(pi)
        inter=collections.Counter(zip(gi,pi))
        takers=collections.defaultdict(collections.Counter)
        for (g,p),c in inter.items(): takers[g][p]+=c
        print(f'== {sc} k={k}')
        for o in st['objects']:
            u=o['instance']
            if o['static'] or u not in gsz: continue
            n=gsz[u]
            iou=0
            for q in {u}|eqs[u]:
                i=inter[(u,q)]; d=n+psz[q]-i
                if d: iou=max(iou,i/d)
            t=tch.get(u); e=eng.get(u)
            tt=t['type'] if t else '-'
            et=e['change'] if e else 'absent'
            ed=f"{e['distance']:.2f}" if e and 'distance' in e else ''
            top=takers[u].most_common(3)
            bad = iou<0.8 or (tt=='-' and et!='unchanged') or (tt!='-' and et=='unchanged')
            tot['objects']+=1
            ch = tt!='-'
            tot['loss_changed' if ch else 'loss_unchanged']+=1-iou
            if ch and tt!='new': tot['moved_truth']+=1; tot['moved_reported']+= et=='moved'
            if not ch: tot['unch']+=1; tot['unch_reported_moved']+= et=='moved'; tot['unch_absent']+= et=='absent'
            if not ch and iou<0.8: tot['unch_bad']+=1
            if u in st.get('changed_since_0',[]):
                news = any(c['instance']==u and c['type']=='new' for s2 in truth['steps'] if s2['k']<=k for c in s2['changes'])
                cat = 'cs0_new' if news else ('cs0_now' if ch else 'cs0_earlier')
                tot[cat]+=1; tot[cat+'_iou']+=iou
            if n<300: tot['small']+=1; tot['small_loss']+=1-iou
            if tt!='-': tot['truth_changed']+=1; tot['iou_changed']+=iou
            if bad or show_all:
                print(f'  uid {u:3d} cls {o["class"]:2d} {o["template"]:14s} n={n:5d} truth={tt:8s} eng={et:9s} {ed:5s} IoU={iou:.2f} takers={top}')
        for u,e in eng.items():
            if e['change']=='appeared':
                top1=collections.Counter(g for g,p in zip(gi,pi) if p==u).most_common(1)
                ov=top1[0][0] if top1 else 1024  # an appeared object left with no points
                tot['appeared']+=1; tot['appeared_clutter' if ov==1024 else ('appeared_new' if tch.get(ov,{}).get('type')=='new' else 'appeared_part')]+=1
            if e['change']=='appeared': print(f'  appeared uid {u} cls {e["class"]} npts={psz[u]} gt-overlap={collections.Counter(g for g,p in zip(gi,pi) if p==u).most_common(2)}')
        for u,t in tch.items():
            if t['type']=='removed': tot['removed']+=1; tot['removed_found']+=eng.get(u,{}).get('change')=='disappeared'
            if t['type']=='removed': print(f'  truth removed {u}: engine {eng.get(u,{}).get("change","absent")}')
print(dict(tot))
